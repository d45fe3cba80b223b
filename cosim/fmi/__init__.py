"""FMI: FMUs as components (fmpy underneath), and the build of the project's own FMUs."""

from __future__ import annotations

__all__ = ["fmu"]


def fmu(path, *, name: str, mapping: dict | None = None, settings: dict | None = None,
        feedthrough: bool = False):
    """An FMI 2.0 or 3.0 FMU as a component (Co-Simulation if it has it, else Model
    Exchange integrated by scipy).

    Parameters
    ----------
    path : str or Path
        The ``.fmu`` file.
    name : str
        Component name.
    mapping : dict, optional
        ``{ours: theirs}``: port names for FMU variables named otherwise.
    settings : dict, optional
        Start values of parameters and inputs, by the FMU's variable names.
    feedthrough : bool
        Whether its outputs depend on its inputs of the same tick.

    Returns
    -------
    Component
        Ports: the FMU's real inputs and outputs (or their mapped names).

    Raises
    ------
    ConfigurationError
        for a file that is not an FMU, an unsupported FMI version or kind, no binary for
        this platform, or a mapping or setting naming a variable the FMU lacks.

    Examples
    --------
    >>> import cosim
    >>> from cosim.fmi.build import build
    >>> c = cosim.fmu(build("reduced", "2.0").path, name="plant")
    >>> c.inputs[:3]
    ('alpha', 'alpha_dot', 'alpha_ddot')
    """
    from cosim.fmi.component import FMUComponent
    return FMUComponent(path, name=name, mapping=mapping, start_values=settings,
                        feedthrough=feedthrough)

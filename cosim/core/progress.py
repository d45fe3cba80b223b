"""A progress bar for one run (tqdm), fed by the master every 100 ticks."""

from __future__ import annotations

__all__ = ["TickProgress"]


class TickProgress:
    """A progress bar for one run, fed by Master.run(progress=...) every 100 ticks;
    silent unless the standard error is a terminal."""

    def __init__(self, desc: str):
        import sys
        self.desc, self.bar = desc, None
        self.enabled = sys.stderr.isatty()

    def __call__(self, tick: int, n_end: int) -> None:
        if not self.enabled:
            return
        if self.bar is None:
            from tqdm import tqdm
            self.bar = tqdm(total=n_end, desc=self.desc, unit="tick", unit_scale=True)
        self.bar.update(tick - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()

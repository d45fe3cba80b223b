"""The performance suite (``run.py``) and its parts (``bench_*.py``)."""

import os

#: the Modelica Reference-FMUs of FMI 2.0 beside the checkout (``../shared``)
REFERENCE_FMUS = os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared",
                              "reference-fmus", "2")


def description(doc: str) -> str:
    """A benchmark's ``--help`` text: the first paragraph of its module docstring, on one
    line (a docstring's first line may end mid-sentence)."""
    return " ".join(doc.split("\n\n")[0].split())

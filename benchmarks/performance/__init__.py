"""The performance suite (``run.py``) and its parts (``bench_*.py``)."""


def description(doc: str) -> str:
    """A benchmark's ``--help`` text: the first paragraph of its module docstring, on one
    line (a docstring's first line may end mid-sentence)."""
    return " ".join(doc.split("\n\n")[0].split())

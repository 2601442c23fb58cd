"""The documentation as the tests read it: README.md and the pages of docs/ (one place, so a section
can move between pages without a test losing it)."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))


def page(name: str) -> str:
    """The text of ``docs/<name>`` (or of ``README.md``)."""
    return (ROOT / name if name == "README.md" else ROOT / "docs" / name).read_text()


#: every page's text, joined (for numbers that may stand on any page)
ALL = "\n\n".join(p.read_text() for p in PAGES)

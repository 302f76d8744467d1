"""`lietorch-cartan reproduce`: the reproductions of the papers' results.

Each section is a module in this package exposing

    TITLE: str
    def run(out_dir: pathlib.Path, progress: Callable[[str], None]) -> str

which computes its results on small embedded defaults, writes its figures (PNG) into
``out_dir`` and returns the Markdown of its section. ``progress(msg)`` advances the terminal
progress bar by one step. Sections are listed in ``SECTIONS`` in report order.

Each section records its checks as claims (``claims.check`` / ``claims.erratum``); the report
opens with the claim index (PASS / FAIL per paper, one row per claim) and the errata.
"""

from __future__ import annotations

import importlib
import pathlib
import time
from collections.abc import Sequence

from . import claims

SECTIONS: tuple[str, ...] = (
    "algebra",
    "colon",
    "selig",
    "lasenby",
    "groundtruth",
    "trajopt",
)


def available_sections() -> list[str]:
    """Section names whose module exists (sections land issue by issue)."""
    found = []
    for name in SECTIONS:
        try:
            importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as err:
            if err.name != f"{__name__}.{name}":
                raise
            continue
        found.append(name)
    return found


def reproduce(out_dir: str | pathlib.Path,
              sections: Sequence[str] | None = None) -> tuple[pathlib.Path, claims.Ledger]:
    """Run the selected sections (all available by default), write ``out_dir/report.md`` and
    return its path and the ledger of claims and errata (``ledger.failed``: the failed ones)."""
    from tqdm.auto import tqdm

    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    names = list(sections) if sections else available_sections()
    unknown = sorted(set(names) - set(SECTIONS))
    if unknown:
        raise ValueError(f"unknown report section(s) {unknown}; choose from {list(SECTIONS)}")
    parts = []
    start_all = time.perf_counter()
    with claims.collecting() as ledger, tqdm(total=len(names), desc="reproduce",
                                             unit="section") as bar:
        for name in names:
            module = importlib.import_module(f"{__name__}.{name}")
            start = time.perf_counter()

            def progress(msg: str, _bar=bar, _name=name) -> None:
                _bar.set_postfix_str(f"{_name}: {msg}")

            body = module.run(out, progress)
            parts.append(f"## {module.TITLE}\n\n{body.strip()}\n\n"
                         f"_section computed in {time.perf_counter() - start:.1f} s_\n")
            bar.update(1)
    head = [f"# lietorch_cartan: reproduction report\n\nSections: {', '.join(names)}; "
            f"computed in {time.perf_counter() - start_all:.0f} s.\n",
            claims.index_markdown(ledger) + "\n", claims.errata_markdown(ledger) + "\n"]
    report = out / "report.md"
    report.write_text("\n".join(head + parts))
    return report, ledger

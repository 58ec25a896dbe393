"""Helper: print a benchmark's report and keep it as benchmarks/results/<name>.txt."""
from pathlib import Path


def report(lines, name: str) -> None:
    text = "\n".join(lines)
    print(text)
    out = Path(__file__).with_name("results")
    out.mkdir(exist_ok=True)
    (out / f"{name}.txt").write_text(text + "\n")

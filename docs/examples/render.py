"""Execute every example (coarse settings) and render it to docs/examples/html/NAME.html (nbconvert's basic
template: the cells and their outputs, no page styling):

    python docs/examples/render.py [NAME.py ...]

The examples are jupytext percent scripts; tests/test_examples.py executes each the same way."""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def execute(name: str, out: str):
    """The executed notebook of example ``name`` (its outputs written under ``out``)."""
    import jupytext
    import nbclient

    os.environ["UCI_EXAMPLE_OUT"] = out
    nb = jupytext.read(os.path.join(HERE, name))
    nbclient.NotebookClient(nb, timeout=900, kernel_name="python3", resources={"metadata": {"path": HERE}}).execute()
    return nb


def examples() -> list[str]:
    return sorted(n for n in os.listdir(HERE) if n[:2].isdigit() and n.endswith(".py"))


def main(names) -> None:
    import tempfile

    from nbconvert import HTMLExporter

    os.makedirs(os.path.join(HERE, "html"), exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for name in names or examples():
            body, _ = HTMLExporter(template_name="basic").from_notebook_node(execute(name, tmp))
            path = os.path.join(HERE, "html", name[:-3] + ".html")
            with open(path, "w", encoding="utf-8") as fh:
                fh.write(body)
            print("wrote", path)


if __name__ == "__main__":
    main(sys.argv[1:])

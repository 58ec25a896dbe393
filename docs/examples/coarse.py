"""The shipped suspension on coarse meshes, for the examples: the parts reduce in seconds (the results are
the coarse model's, not the shipped one's — run the shipped system for those)."""
import os
from importlib import resources

#: where the examples write (the test sets it to a temporary folder)
OUT = os.environ.get("UCI_EXAMPLE_OUT", os.path.join(os.getcwd(), "example_out"))


def suspension(name: str = "coarse.toml", body: str = "ladder", step: float = 7.0, start: float = 1.0,
               stop: float = 500.0) -> str:
    """Write the shipped suspension with coarse parts (``body``: "ladder" or "floor_panel", the latter with its
    cabin) to ``OUT/name`` and return its path."""
    text = (resources.files("orchestrator.systems") / "suspension_ladder.toml").read_text()
    text = text.replace('model = "link_arm"\n', 'model = "link_arm"\nparameters = { mesh_size = 0.02 }\n')
    text = text.replace("length = 0.060 }", "length = 0.060, n_radial = 3 }")
    car = ('parameters = { mesh_size = [0.05, 0.025, 0.025] }' if body == "ladder" else
           'parameters = { design = "floor_panel", mesh_size = [0.17, 0.1, 0.03], freq_limit = 500.0 }\nntf = "model"')
    text = text.replace('model = "car_body"  # design "ladder", the kind\'s default\n', f'model = "car_body"\n{car}\n')
    text = text.replace("start = 1.0\nstop = 500.0\nstep = 1.0", f"start = {start}\nstop = {stop}\nstep = {step}")
    os.makedirs(OUT, exist_ok=True)
    path = os.path.join(OUT, name)
    with open(path, "w") as fh:
        fh.write(text)
    return path

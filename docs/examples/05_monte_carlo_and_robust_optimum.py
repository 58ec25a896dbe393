# %% [markdown]
# # Monte Carlo and a robust optimum
#
# Mounting tolerances and rubber batches scatter the power into the body. `uci uncertainty` samples them
# (Latin hypercube here) and gives per-line quantiles and rank correlations; `uci optimise` then looks for
# the bushing angle with the lowest band power — and, with `--robust`, for the one whose power stays low over
# the mounting tolerance.

# %%
import csv
import os

from coarse import OUT, suspension
from IPython.display import Image, display

from orchestrator.cli import main

system = suspension("mc.toml", step=10.0)
assert main(["uncertainty", system, "--sample", "bushing1.angle_z=uniform(-5,5)",
             "--sample", "bushing1.loss_scale=uniform(0.8,1.2)", "--samples", "32", "--method", "lhs",
             "--out", os.path.join(OUT, "mc"), "--no-progress"]) == 0
print(sorted(os.listdir(os.path.join(OUT, "mc"))))

# %%
pngs = [p for p in sorted(os.listdir(os.path.join(OUT, "mc"))) if p.endswith(".png")]
display(Image(os.path.join(OUT, "mc", pngs[0])))

# %%
assert main(["optimise", system, "--vary", "bushing1.angle_z=-30:30", "--objective", "power:10:100",
             "--robust", "3", "--popsize", "6", "--maxiter", "4", "--seed", "1",
             "--out", os.path.join(OUT, "optimum"), "--no-progress"]) == 0
with open(os.path.join(OUT, "optimum", [p for p in os.listdir(os.path.join(OUT, "optimum"))
                                        if p.endswith(".csv")][0])) as fh:
    print(fh.read()[:600])

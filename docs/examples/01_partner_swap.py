# %% [markdown]
# # Swapping in a partner's component
#
# The OEM runs the suspension (link arm → two rubber bushings → car body). A supplier delivers the car body
# as reduced matrices from their own FE code. The OEM exports the interface agreement, the supplier wraps
# the matrices into an FMU against it (`uci wrap`, which runs the acceptance test), and the OEM runs the
# system with the FMU in place of its own body. The power into the body must not change. The same steps on
# the command line: `docs/partner-example.md`.

# %%
import os

import numpy as np
from coarse import OUT, suspension

from orchestrator.cli import main
from orchestrator.model import build_system
from orchestrator.registry import make_builtin

system = suspension("partner.toml")
with build_system(system, progress=False) as m:
    own = m.evaluate()
print(f"{len(own.f_hz)} lines, power into the car at 100-ish Hz: {own.power_total[14, 0]:.3e} W")

# %% [markdown]
# The supplier's side: their reduced matrices (here this project's own coarse body stands in for their
# model, its interface DOFs first), wrapped against the OEM's agreement.

# %%
body = make_builtin("car_body", {"mesh_size": [0.05, 0.025, 0.025]}, "car")
np.savez(os.path.join(OUT, "car_km.npz"), K=body.S, M=body.W, K_eta=body.S_eta)
assert main(["agreement", system, "car", "--out", os.path.join(OUT, "car.toml")]) == 0
assert main(["wrap", os.path.join(OUT, "car_km.npz"), "--agreement", os.path.join(OUT, "car.toml"),
             "--out", os.path.join(OUT, "supplier", "car.fmu")]) == 0

# %% [markdown]
# The OEM's side: the same system with the supplier's FMU as the car body.

# %%
text = open(system).read().replace('[components.car]\nmodel = "car_body"\nparameters = { mesh_size = [0.05, 0.025, 0.025] }',
                                   f'[components.car]\nfmu = "{os.path.join(OUT, "supplier", "car.fmu")}"')
swapped = os.path.join(OUT, "swapped.toml")
open(swapped, "w").write(text)
with build_system(swapped, progress=False) as m:
    theirs = m.evaluate()
diff = np.abs(theirs.power_total - own.power_total).max() / np.abs(own.power_total).max()
print(f"largest difference in the power into the car: {diff:.1e} of its maximum")
assert diff < 1e-9

# %%
import matplotlib.pyplot as plt

fig, ax = plt.subplots(figsize=(7, 3.5))
ax.semilogy(own.f_hz, own.power_total[:, 0], label="OEM's body")
ax.semilogy(theirs.f_hz, theirs.power_total[:, 0], "--", label="supplier's FMU")
ax.set_xlabel("frequency [Hz]")
ax.set_ylabel("power into the car [W]")
ax.legend()
plt.show()

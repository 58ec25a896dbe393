# %% [markdown]
# # A sweep on a Dask cluster
#
# `uci sweep` runs its grid in checkpointed chunks on local processes or on any `dask.distributed` scheduler
# (`--scheduler tcp://HOST:8786`). Here a local cluster of two worker processes stands in for a real one,
# and the result equals the run on local processes.

# %%
import os

import numpy as np
from coarse import OUT, suspension
from dask.distributed import LocalCluster

from orchestrator.sweep import run_sweep

system = suspension("sweep.toml", step=10.0)
vary = ["bushing1.angle_z=0:90:45", "bushing2.angle_y=60:120:30"]
with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
    print(run_sweep(system, vary, os.path.join(OUT, "sweep_dask"), scheduler=cluster.scheduler_address,
                    progress=False)[0])
print(run_sweep(system, vary, os.path.join(OUT, "sweep_local"), progress=False)[0])

# %%
a = np.genfromtxt(os.path.join(OUT, "sweep_dask", "sweep.csv"), delimiter=",", names=True)
b = np.genfromtxt(os.path.join(OUT, "sweep_local", "sweep.csv"), delimiter=",", names=True)
print(a.dtype.names[:6])
same = all(np.array_equal(a[n], b[n], equal_nan=True) for n in a.dtype.names)
print("the Dask run equals the local one:", same)
assert same

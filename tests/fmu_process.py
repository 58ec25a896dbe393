"""Helper: run FMU code in a child process, so the pytest process never hosts an FMU's native layer."""


def run_script(code, *args, env=None, teardown=True):
    """Run code that loads FMUs in its own process; it prints ``RESULT <json>``, which is returned.

    The process ends through the normal interpreter teardown (the FMUs' libraries are finalised at exit), so
    a crash at exit fails the test like any other. ``teardown=False`` is only for code that hosts an FMU
    built with pythonfmu's own export library, whose fault corrupts the process that instantiated it: that
    process then leaves with ``os._exit`` after removing the unpacked FMUs."""
    import json
    import subprocess
    import sys

    if not teardown:
        code = code + ("\nimport os as _os, sys as _sys\n_sys.stdout.flush(); _sys.stderr.flush()\n"
                       "_l = _sys.modules.get('fmus.loader')\n_l and _l._cleanup()\n_os._exit(0)\n")
    proc = subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True,
                          timeout=600, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(next(ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT "))[7:])

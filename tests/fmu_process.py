"""Helper: run FMU code in a child process (pythonfmu 0.7 FMUs can crash interpreter teardown)."""


def run_script(code, *args, env=None):
    """Run code that loads FMUs in its own process (it prints ``RESULT <json>`` and leaves with
    os._exit): the pytest process never loads a pythonfmu FMU, whose native layer can corrupt the
    interpreter at teardown."""
    import json
    import subprocess
    import sys

    # the script's RESULT line is printed with flush=True; leaving with os._exit skips the interpreter
    # teardown, where a pythonfmu FMU's native layer can abort the process after the work is done
    # (the unpacked FMUs are removed first: os._exit skips the loader's atexit clean-up)
    code = code + ("\nimport os as _os, sys as _sys\n_sys.stdout.flush(); _sys.stderr.flush()\n"
                   "_l = _sys.modules.get('fmus.loader')\n_l and _l._cleanup()\n_os._exit(0)\n")
    proc = subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True,
                          timeout=600, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(next(ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT "))[7:])

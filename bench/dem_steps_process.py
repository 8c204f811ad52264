"""A resident bench_dem_steps process, for the scripts that time DEM runs in turns (ab_steps.py,
scan_steps.py, speedup_steps.py, speedup_ab.py, together_steps.py): start one on a state, then
advance it a number of steps at a time and read back its particle-steps per second."""
import subprocess


def start(binary, config, threads, cores):
    """bench_dem_steps CONFIG THREADS pinned to `cores` (taskset list); returns (process, grains).
    Its stderr (the thread shares, or what went wrong) goes to ours."""
    p = subprocess.Popen(["taskset", "-c", cores, binary, config, str(threads)], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, text=True, bufsize=1)
    line = p.stdout.readline()
    if not line.startswith("ready"):
        raise SystemExit(f"{binary} {config}: did not start ({line.strip()!r})")
    return p, int(line.split()[1])


def step(p, n):
    """Advances the process n steps; returns its particle-steps per second."""
    p.stdin.write(f"{n}\n")
    p.stdin.flush()
    return float(p.stdout.readline().split()[2])


def step_together(processes, n):
    """Advances every process n steps at the same time; returns their particle-steps per second."""
    for p in processes:
        p.stdin.write(f"{n}\n")
        p.stdin.flush()
    return [float(p.stdout.readline().split()[2]) for p in processes]


def stop(processes):
    for p in processes:
        p.stdin.close()
        p.wait()

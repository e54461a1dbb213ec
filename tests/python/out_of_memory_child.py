"""Run by test_errors.py in its own process: allocations fail under an address-space limit."""
import resource, sys
import numpy as np
import dsp

def vm_bytes():
    for line in open("/proc/self/status"):
        if line.startswith("VmSize:"):
            return int(line.split()[1]) * 1024
small = dsp.Planner(dsp.Grid(np.zeros((100, 100), dtype=np.uint8)))
big = np.zeros((6000, 6000), dtype=np.uint8)  # 36 MB; a planner on it needs > 100 MB
grid = dsp.Grid(big)
limit = vm_bytes() + 60 * 2**20
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
try:
    dsp.Planner(grid)
    print("no error")
except MemoryError as e:
    print("MemoryError:", e)
try:
    small.update_map(grid)
    print("no error")
except MemoryError as e:
    print("MemoryError:", e)
try:
    small.plan((0, 0), (5, 5))
except RuntimeError as e:
    print("RuntimeError:", e)

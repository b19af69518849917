"""Peak resident memory of this process, in kB: VmHWM of /proc/self/status.

Not resource.getrusage(RUSAGE_SELF).ru_maxrss: on Linux that keeps the
high-water mark across exec, and Python's subprocess starts children with
vfork, so a child's ru_maxrss is at least its parent's peak (a bench.py that
has imported numba and run kernels made every fast-engine child read ~230 MB
whatever it did). VmHWM belongs to the process's own address space, which
exec creates afresh.
"""
import resource


def peak_rss_kb():
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss

"""The cost of calling the workbench from Python, against the same library calls in Rust
(`cargo bench --bench model -- "trim design as a request"` and
`cargo bench --bench closed_loop -- "simulate as a request"`).

    python python/bench/overhead.py
"""

from __future__ import annotations

import timeit

import waverider as wr
from waverider import _native


def per_call(stmt, number: int, repeat: int = 7) -> float:
    """The best of `repeat` timings of `number` calls, per call, s."""
    return min(timeit.repeat(stmt, number=number, repeat=repeat)) / number


def main() -> None:
    rows = [
        ("waverider.trim(20_000, 4.0)  (Trim object)", per_call(lambda: wr.trim(20_000, 4.0), 20_000)),
        ("_native.trim(20_000, 4.0)  (dict)", per_call(lambda: _native.trim(20_000.0, 4.0), 20_000)),
        (
            'waverider.simulate("unhealthy-launch", record=False)  (60 s, 6000 steps)',
            per_call(lambda: wr.simulate("unhealthy-launch", record=False), 20),
        ),
        (
            'waverider.simulate("unhealthy-launch")  (+ 6001-sample trajectory as NumPy)',
            per_call(lambda: wr.simulate("unhealthy-launch"), 20),
        ),
    ]
    width = max(len(name) for name, _ in rows)
    for name, seconds in rows:
        unit, scale = ("µs", 1e6) if seconds < 1e-3 else ("ms", 1e3)
        print(f"{name:<{width}}  {seconds * scale:9.2f} {unit}")


if __name__ == "__main__":
    main()

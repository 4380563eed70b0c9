"""Benchmarks with their naive baselines: ``relaysim bench`` writes ``reports/benchmarks.md``.

Each hot path (propagation, contact windows, the network engines and relay matrix,
batch trilateration) runs beside a naive baseline on the same inputs in the same run;
the figures to watch are the ratios. Nothing here is imported by the simulator itself,
and no test asserts a timing.
"""

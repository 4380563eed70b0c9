"""Seed 003 (rates, buffers, relay): the paper's tables from the bundled scenarios, the
site fits, the Tempel 2 ensemble, the fixed-site regression and the relay what-if."""

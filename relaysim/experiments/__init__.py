"""The papers' experiments, one subpackage per seed; `relaysim reproduce` runs them all."""

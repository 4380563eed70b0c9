"""One run of a scenario: propagation, the stages (visibility, network, ranging), the
headline figures of a run, and the output directory it is written to."""

"""Studies on top of the simulation: the paper's validation cases, sweeps, compaction, identification,
tracking, rigs, reports and plots."""

"""Studies on top of the simulation, by kind: :mod:`.runs` (what runs the model: the named
studies, the paper's validation cases, sweeps, identification, tracking, rigs, convergence and
speed sweeps), :mod:`.analysis` (what reads results: agreement metrics, the paper's reference
signals, the locomotion numbers, compaction, compaction at field scale) and :mod:`.views` (what a
reader looks at: plots, animation, the 3-D scene, the report)."""

"""Studies that read results: agreement metrics (TIC, paper eq. 6), the paper's reference
signals, the locomotion numbers of a run, soil compaction under the tracks and at field scale."""

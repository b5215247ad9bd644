"""Studies that run the model: the named studies (:mod:`.registry`), the paper's validation cases
(:mod:`.validation`), sweeps (:mod:`.sweep`), identification of the reduced model, closed-loop
tracking, the soil test rigs, the convergence and speed sweeps."""

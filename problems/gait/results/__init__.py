"""Outcomes of gait solves: tables (:mod:`.tables`), metrics (:mod:`.metrics`), forward-dynamics
validation (:mod:`.resimulation`), figures (:mod:`.plots`) and result files (:mod:`.files`; a model's inverse dynamics:
:mod:`.inverse_dynamics_files`)."""

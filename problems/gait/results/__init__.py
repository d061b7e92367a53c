"""Outcomes of gait solves: tables (:mod:`.tables`), metrics (:mod:`.metrics`), forward-dynamics
validation (:mod:`.resimulation`), one full stride (:mod:`.stride`), the clinical convention and
each side's cycle (:mod:`.convention`, :mod:`.clinical`), comparison bands (:mod:`.normative`),
figures (:mod:`.plots`), OpenSim result files (:mod:`.opensim_files`), activations against EMG
(:mod:`.electromyography`), every result file of a solve (:mod:`.files`) and of a model's inverse
dynamics (:mod:`.inverse_dynamics_files`)."""

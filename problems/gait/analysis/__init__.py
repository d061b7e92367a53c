"""Biomechanical analysis of measured motion: link-segment (:mod:`.link_segment`) and generalized
(:mod:`.inverse_dynamics`) inverse dynamics, OpenSim's inverse dynamics tool for any model
(:mod:`.model_inverse_dynamics`, with :mod:`.model_loads` for ExternalLoads on a model and
:mod:`.gait_kinetics` for residuals and leg moments), static optimization
(:mod:`.static_optimization`), joint reaction forces (:mod:`.joint_reactions`) and the
treadmill-trial pipeline (:mod:`.trial`)."""

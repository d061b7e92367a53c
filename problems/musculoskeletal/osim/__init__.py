"""Import OpenSim models (.osim, file format 3.x and 4.x), planar or in 3-D.

``load_osim(path, dimension=3, path_set=..., force_sets=..., contact_geometry_sets=...,
sphere_lift=...)`` keeps the model spatial (``spatial.spatial_model``: every body a segment, every
joint a CustomJoint or WeldJoint, coordinate couplers substituted, markers, function-based paths,
force and contact geometry set files; see its docstring). ``load_osim(path) -> Model`` (importer,
dimension=2) runs three steps, each usable on its own:

1. ``parse_osim(path) -> OsimModel`` (document): the XML as plain Python descriptions (3-D numbers
   as in the file). Supported: Body (mass, COM, inertia; bodies); PinJoint, PlanarJoint,
   SliderJoint, WeldJoint, CustomJoint (SpatialTransform axes driven by Constant, LinearFunction,
   PolynomialFunction, SimmSpline, MultiplierFunction of one coordinate; joints, functions);
   Coordinate (range, default, locked); DeGrooteFregly2016Muscle (Millard2012EquilibriumMuscle,
   Millard2012AccelerationMuscle, Thelen2003Muscle and RigidTendonMuscle are converted to it with
   a warning, as Moco's DeGrooteFregly2016Muscle::replaceMuscles does; muscles) with GeometryPath
   (PathPoint, ConditionalPathPoint, MovingPathPoint; paths); CoordinateActuator and
   CoordinateLimitForce (forces); SmoothSphereHalfSpaceForce with its ContactSphere /
   ContactHalfSpace (contact). Anything else that changes the dynamics (wrap objects, constraints,
   other forces or joints, prescribed coordinates, reversed joints) raises ``ModelError`` naming
   the element; elements that cannot change the dynamics (display geometry, markers, empty sets,
   controllers, probes) are listed in one ``OsimImportWarning``.
2. ``planarize(osim) -> PlanarModel`` (planar): checks that every joint moves in the x-y plane
   (rotations about z only, no coordinate-driven translation along z, frame orientations about z
   only) and reduces it: welded bodies are merged into their parent (mass, COM and inertia
   combined exactly), each remaining body is a segment whose joint keeps its rotations about +-z
   and in-plane translations.
3. ``to_model(planar) -> Model`` (problems.musculoskeletal classes; importer): each joint becomes
   a ``CustomJoint`` with the same TransformAxes (translations along the parent frame's axes,
   then the rotations, as OpenSim composes them), each contact half-space a ``HalfSpace``.

What the planar reduction drops or keeps (exact for motion in the x-y plane):
- inertia: only I_zz about the COM enters planar dynamics; I_xx, I_yy, I_xy, I_xz, I_yz and the
  COM's z offset only load the out-of-plane constraints.
- contact spheres: the sphere's z coordinate does not change its penetration of the floor (a plane
  containing the z axis), so it is dropped.
- muscle paths: every rotation is about z, so each path point keeps a constant world z (its bodies'
  z offsets plus its own). The z is kept, so path lengths equal OpenSim's 3-D lengths (dropping it
  would shorten glut_max of 2D_gait.osim by 16.5 mm, 11 % of its optimal fiber length).
- conditional path points switch over +-0.05 rad (problems.musculoskeletal.paths.points), OpenSim
  sharply.
- activation dynamics smoothing: the file's ``activation_dynamics_smoothing`` or OpenSim's default
  0.1 (not this toolbox's default 10): Moco's 2D walking optimum is only reproduced with 0.1.
- CoordinateActuators become ``model.actuators`` (problems.musculoskeletal.CoordinateActuator).
- muscles' default_activation, min_control, max_control, ignore_tendon_compliance and
  ignore_activation_dynamics are not read: the OCP sets excitation bounds, the tendon model and
  activation dynamics.
"""
from problems.musculoskeletal.osim.document import parse_osim
from problems.musculoskeletal.osim.importer import OsimImportWarning, load_osim, to_model
from problems.musculoskeletal.osim.planar import planarize
from problems.musculoskeletal.osim.spatial import spatial_model

__all__ = ["OsimImportWarning", "load_osim", "parse_osim", "planarize", "spatial_model", "to_model"]

"""Musculoskeletal models in CasADi, planar or 3-D: segment-tree dynamics, muscles, contact,
passive joint elements, the default 9-DOF planar gait model and forward simulation.

Where things go (one contract per element kind, each with a numbered "to add one" docstring):
``algebra/`` (planar and spatial vector algebra), ``joints.py`` (joints), ``muscles/base.py``,
``paths/base.py``, ``contact/base.py``, ``passive/base.py``; ``operators.py``: Moco-style model
operators (Model -> new Model)."""
from problems.musculoskeletal.joints import (Coordinate, CoordinateCoupler, CustomJoint, FreeJoint,
                                             Frame, GimbalJoint, Joint, PinJoint, PlanarJoint,
                                             Rotation, Segment, SliderJoint, TransformAxis,
                                             Translation, UniversalJoint, WeldJoint)
from problems.musculoskeletal.paths.points import (ConditionalPathPoint, MovingPathPoint,
                                                   MusclePath, PathPoint)
from problems.musculoskeletal.muscles.degroote2016 import Muscle
from problems.musculoskeletal.contact.base import GroundReaction, HalfSpace
from problems.musculoskeletal.contact.smooth_sphere import ContactSphere
from problems.musculoskeletal.passive.joint_limits import PassiveJoint
from problems.musculoskeletal.actuators import CoordinateActuator
from problems.musculoskeletal.markers import Marker
from problems.musculoskeletal.model import Model
from problems.musculoskeletal.gait_model import gait_model
from problems.musculoskeletal.simulate import simulate, modified_euler

__all__ = ["Coordinate", "CoordinateCoupler", "CustomJoint", "FreeJoint", "Frame", "GimbalJoint",
           "Joint", "PinJoint", "PlanarJoint", "Rotation", "Segment", "SliderJoint",
           "TransformAxis", "Translation", "UniversalJoint", "WeldJoint", "ConditionalPathPoint",
           "MovingPathPoint", "MusclePath", "PathPoint", "Muscle", "ContactSphere",
           "CoordinateActuator", "GroundReaction", "HalfSpace", "PassiveJoint", "Marker", "Model",
           "gait_model", "simulate", "modified_euler"]

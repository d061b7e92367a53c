"""A FunctionBasedPathSet file (the input of Moco's ModOpReplacePathsWithFunctionBasedPaths, e.g.
subject_walk_scaled_FunctionBasedPathSet.xml) read into {muscle name: FunctionBasedPath}.

Each <FunctionBasedPath name="/forceset/<muscle>"> lists its coordinates as component paths
'/jointset/<joint>/<coordinate>' in <coordinate_paths> (OpenSim 4.5 files; <coordinates> in
earlier development versions) and a <length_function> holding a MultivariatePolynomialFunction
(the only type such files contain). Moment-arm and lengthening-speed functions are rejected: here
both come from the length function by automatic differentiation.
"""
from __future__ import annotations

from problems.errors import ModelError
from problems.musculoskeletal.function_based_path import FunctionBasedPath, MultivariatePolynomial
from problems.musculoskeletal.osim.xml_file import document_element
from problems.musculoskeletal.osim.xml_reader import set_objects

_COORDINATE_TAGS = ("coordinate_paths", "coordinates")
_DERIVED = ("moment_arm_functions", "lengthening_speed_function")
_VISUAL_ONLY = ("Appearance",)


def read_path_set(path) -> dict:
    """{muscle name: FunctionBasedPath} of a FunctionBasedPathSet file; ModelError naming the file
    and element for anything else than the format above."""
    set_el, rd = document_element(path, ("Set_FunctionBasedPath_", "FunctionBasedPathSet"))
    paths = {}
    for el in set_objects(set_el):
        if el.tag != "FunctionBasedPath":
            raise ModelError(f"{rd.where(el)}: expected <FunctionBasedPath> in the path set")
        muscle = _muscle_name(rd, el)
        if muscle in paths:
            raise ModelError(f"{rd.where(el)}: a second path for muscle {muscle!r}")
        paths[muscle] = parse_function_based_path(rd, el)
    return paths


def check_path_set(paths: dict, muscles, coordinates, source: str):
    """ModelError if the path set names a muscle or a coordinate that the model lacks."""
    unknown = sorted(set(paths) - set(muscles))
    if unknown:
        raise ModelError(f"{source}: the path set names muscles the model lacks: {unknown}")
    for muscle, path in paths.items():
        missing = [c for c in path.coordinates if c not in coordinates]
        if missing:
            raise ModelError(f"{source}: the path of {muscle!r} uses coordinates the model lacks: "
                             f"{missing}")


def _muscle_name(rd, el):
    parts = (el.get("name") or "").split("/")
    if len(parts) != 3 or parts[0] or parts[1] != "forceset" or not parts[2]:
        raise ModelError(f"{rd.where(el)}: the name must be the muscle's path '/forceset/<muscle>'")
    return parts[2]


def parse_function_based_path(rd, el):
    """FunctionBasedPath of a <FunctionBasedPath> element (of a path set, or a muscle's path)."""
    for child in el:
        if not isinstance(child.tag, str) or child.tag in _VISUAL_ONLY:
            continue
        if child.tag in _DERIVED and (len(child) or (child.text or "").strip()):
            raise ModelError(f"{rd.where(el)}: <{child.tag}> is not supported: moment arms and "
                             "lengthening speed are derived from <length_function> by automatic "
                             "differentiation")
        if child.tag not in _COORDINATE_TAGS + _DERIVED + ("length_function",):
            raise ModelError(f"{rd.where(el)}: unexpected element <{child.tag}>")
    tag = next((t for t in _COORDINATE_TAGS if el.find(t) is not None), _COORDINATE_TAGS[0])
    coordinates = [_coordinate_name(rd, el, p) for p in rd.text(el, tag).split()]
    holder = el.find("length_function")
    functions = [] if holder is None else [c for c in holder if isinstance(c.tag, str)]
    if len(functions) != 1:
        raise ModelError(f"{rd.where(el)}: <length_function> must hold one function, found "
                         f"{len(functions)}")
    where = f"{rd.where(el)} <length_function>"
    return FunctionBasedPath(coordinates, _polynomial(rd, functions[0], where), rd.where(el))


def _coordinate_name(rd, el, path_text):
    parts = path_text.split("/")
    if len(parts) != 4 or parts[0] or parts[1] != "jointset" or not parts[2] or not parts[3]:
        raise ModelError(f"{rd.where(el)}: coordinate path {path_text!r} is not of the form "
                         "'/jointset/<joint>/<coordinate>'")
    return parts[3]


def _polynomial(rd, fn, where):
    if fn.tag != "MultivariatePolynomialFunction":
        raise ModelError(f"{where}: unsupported function <{fn.tag}> (supported: "
                         "MultivariatePolynomialFunction)")
    raw = rd.text(fn, "coefficients").split()
    try:
        coefficients = [float(v) for v in raw]
    except ValueError:
        bad = next(v for v in raw if not _is_float(v))
        raise ModelError(f"{where}: <coefficients> holds {bad!r}, not a number") from None
    return MultivariatePolynomial(coefficients, rd.number(fn, "dimension"), rd.number(fn, "order"),
                                  name=where)


def _is_float(text):
    try:
        float(text)
    except ValueError:
        return False
    return True

"""Reactive layer: diffeomorphic sensor-based navigation, gripping, CBF-QP safety filter, replanning
checks (docs/concepts/reactive-control.md#reactive-control)."""

from rip_opt.reactive.controller import ControlStep, ReactiveController, integrate_unicycle
from rip_opt.reactive.diffeomorphism import (
    DiffeoJet,
    Diffeomorphism,
    DiffeomorphismCache,
    build_diffeomorphism,
    update_diffeomorphism,
)
from rip_opt.reactive.gripping import gripped_disk, gripping_inputs, gripping_jacobian, held_object_center
from rip_opt.reactive.range_sensor import RangeScan, RangeSensor, simulate_range_scan
from rip_opt.reactive.replanning import ReplanDecision, check_replanning
from rip_opt.reactive.sensed import SensedWorld, SensingResult, clearance, sense

__all__ = [
    "ControlStep",
    "DiffeoJet",
    "Diffeomorphism",
    "DiffeomorphismCache",
    "RangeScan",
    "RangeSensor",
    "ReactiveController",
    "ReplanDecision",
    "SensedWorld",
    "SensingResult",
    "build_diffeomorphism",
    "check_replanning",
    "clearance",
    "gripped_disk",
    "gripping_inputs",
    "gripping_jacobian",
    "held_object_center",
    "integrate_unicycle",
    "sense",
    "simulate_range_scan",
    "update_diffeomorphism",
]

"""Planners over the fire world: UCT, surveillance, suppression, hierarchy, early dispatch.

``make_controller`` builds the hierarchical planner a run uses; the pieces are exported for
experiments and tests.
"""

from planners.asr import ASRConfig
from planners.dispatch import DispatchConfig, EarlyDispatch, linear_regression
from planners.factory import SUPPRESSION, SURVEILLANCE, make_controller
from planners.firefighting import FirefightingPlanner
from planners.hierarchical import HierarchicalPlanner
from planners.mcts import MCTS, MCTSConfig, SearchInfo
from planners.suppression import SuppressionConfig, SuppressionPlanner
from planners.surveillance import SurveillanceConfig, SurveillancePlanner

__all__ = [
    "MCTS",
    "SUPPRESSION",
    "SURVEILLANCE",
    "ASRConfig",
    "DispatchConfig",
    "EarlyDispatch",
    "FirefightingPlanner",
    "HierarchicalPlanner",
    "MCTSConfig",
    "SearchInfo",
    "SuppressionConfig",
    "SuppressionPlanner",
    "SurveillanceConfig",
    "SurveillancePlanner",
    "linear_regression",
    "make_controller",
]

"""Shared test configuration: headless plotting, a hypothesis profile sized for CI, the ``slow`` mark.

``python -m pytest -m "not slow"`` is the fast subset (under a minute on two cores, at least one test of
every module); the full suite (README, CI) runs everything.  Tests are slow when marked
``@pytest.mark.slow`` in their module, listed in :data:`SLOW_TESTS` (measured with ``--durations``: 0.4 s
or more, all parameters together), or when they use a module fixture that runs whole missions or builds
the site (:data:`SLOW_FIXTURES`).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import matplotlib
import pytest
from hypothesis import HealthCheck, settings

matplotlib.use("Agg")

# The tests live in one folder per layer (tests/symbolic/, tests/sim/, ...), without __init__.py, so test
# module names stay unique across folders.  A few tests share helpers with a test module of another layer
# (the LTL lasso semantics of symbolic/test_symbolic_oracle.py, the clearance recomputation of
# sim/test_carry_through_doors.py); every layer folder is put on sys.path so those imports resolve as in
# one flat folder, and tests/ itself holds the plain helpers (random_paths.py, scenario_template.py).
_TESTS = Path(__file__).resolve().parent
sys.path[1:1] = [str(p) for p in sorted(_TESTS.iterdir()) if p.is_dir() and p.name not in ("data", "__pycache__")
                 and str(p) not in sys.path]

settings.register_profile(
    "ci", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
settings.register_profile("dev", max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("ci" if os.environ.get("CI") else "dev")


#: Module fixtures that run whole missions (or the documentation build); every test using one is slow.
SLOW_FIXTURES: dict[str, str | tuple[str, ...]] = {
    "tests/sim/test_paper_missions.py": "missions",
    "tests/informative/test_informative_optimality.py": "results",
    "tests/docs/test_docs_site.py": "site",
    "tests/viz/test_viz_mcap.py": "result",
    "tests/viz/test_viz_html.py": "result",
    "tests/viz/test_viz_plots.py": "run",
    "tests/viz/test_viz_figures_agree.py": ("rearrangement", "front"),
}

#: Test functions measured at 0.4 s or more (all parameters together) with ``--durations=0``, and those the
#: fast subset measured at 1.6 s or more under a loaded two-core machine (the subset's budget is 60 s on two
#: cores; no test of it takes 10 s on one quiet core).
SLOW_TESTS = frozenset({
    "tests/agent/test_agent_world.py::test_a_movable_object_in_the_only_doorway_is_moved_aside_not_certified_as_a_wall",
    "tests/cli/test_plan_command.py::test_plan_command_prints_and_draws",
    "tests/formulations/test_cbf_qp.py::test_daqp_fast_path_is_exact_whatever_its_previous_call",
    "tests/informative/test_bound_geometry.py::test_a_shared_cache_reuses_the_domain_and_stays_below_brute_force",
    "tests/informative/test_bound_geometry.py::test_hidden_regions_hold_only_hidden_points",
    "tests/informative/test_bound_geometry.py::test_reach_and_visibility_contain_every_random_path",
    "tests/informative/test_chord_reach.py::test_an_empty_tube_only_where_the_plain_reach_allows_a_reading",
    "tests/informative/test_chord_reach.py::test_tightened_bound_certifies_the_wall_end_instances",
    "tests/informative/test_chord_reach.py::test_tube_holds_every_random_path",
    "tests/informative/test_chord_reach.py::test_tube_holds_random_paths_round_a_non_convex_blocker",
    "tests/informative/test_informative_geodesic.py::test_forced_seeds_keep_exact_costs_and_the_bound",
    "tests/informative/test_informative_geodesic.py::test_graft_refuses_moves_that_break_the_rules",
    "tests/informative/test_informative_geodesic.py::test_seeds_close_the_certified_gap_on_a_wall_gap_instance",
    "tests/informative/test_informative_maze.py::test_planner_finds_the_single_corridor_in_95_percent_of_seeds",
    "tests/informative/test_informative_soundness.py::test_escalation_finds_what_the_first_budget_misses",
    "tests/packaging/test_static_resolution.py::test_mypy_resolves_formulations_names",
    "tests/sim/test_release_regressions.py::test_another_spot_beside_an_untouchable_blocker",
    "tests/sim/test_release_regressions.py::test_centroid_under_an_unknown_obstacle",
    "tests/sim/test_sim_audit_recurrence.py::test_the_audit_judges_the_task_that_ran",
    "tests/sim/test_sim_caged_object.py::test_a_caged_object_fails_naming_the_sensed_walls",
    "tests/sim/test_sim_release_reason.py::test_a_bin_covered_by_an_unmapped_crate_is_named",
    "tests/sim/test_sim_safety.py::test_driving_into_the_wall_is_a_collision_with_where_and_when",
    "tests/sim/test_sim_sensing_hull.py::test_sensed_hulls_equal_the_hull_of_all_points_along_random_scans",
    "tests/sweep/test_sweep_dask.py::test_unreachable_scheduler_is_our_error",
    "tests/symbolic/test_symbolic_size_limit.py::test_cli_ltl_refuses_with_exit_2",
    "tests/symbolic/test_symbolic_size_limit.py::test_exploding_formulas_are_refused",
    "tests/viz/test_viz_figures_agree.py::test_legend_lists_only_what_is_drawn",
    "tests/viz/test_viz_figures_agree.py::test_plan_prints_the_cost_once_and_explains_its_figure",
    "tests/viz/test_viz_figures_agree.py::test_title_and_summary_count_fix_moves_alike",
    "tests/viz/test_viz_html.py::test_events_at_one_instant_are_in_causal_order",
    "tests/viz/test_viz_mcap.py::test_run_takes_a_start_time",
    "tests/world/test_hostile_inputs.py::test_junk_scenarios_into_run_mission_give_a_result",
    "tests/world/test_prior_correlations.py::test_a_correlated_reading_that_does_not_come_is_learnt_not_replanned_forever",
    "tests/belief/test_belief.py::test_filter_is_consistent_chi_square",
    "tests/belief/test_belief.py::test_sequential_kalman_equals_batch_least_squares",
    "tests/cli/test_bench_command.py::test_cbf_qp_suite_reports_qpbenchmark_statistics",
    "tests/cli/test_bench_command.py::test_ltl_suite_rows_match_direct_translation_and_resume",
    "tests/cli/test_bench_command.py::test_missions_benchmark_script_quick",
    "tests/cli/test_bench_command.py::test_refine_and_planner_suites_write_one_row_per_trial",
    "tests/bench/test_refine_benchmark.py::test_quick_refine_benchmark_writes_csv_and_markdown",
    "tests/formulations/test_cbf_qp.py::test_cvxpy_and_fast_path_match_active_set_reference",
    "tests/formulations/test_cbf_qp.py::test_daqp_fast_path_is_exact_on_random_instances",
    "tests/formulations/test_cbf_qp.py::test_daqp_fast_path_is_exact_when_the_barriers_are_infeasible",
    "tests/formulations/test_cbf_qp.py::test_fast_path_agrees_with_plain_cvxpy_clarabel",
    "tests/formulations/test_cbf_qp.py::test_fast_path_agrees_with_plain_cvxpy_clarabel_on_random_instances",
    "tests/formulations/test_cbf_qp.py::test_robot_driven_at_an_obstacle_never_touches_it",
    "tests/formulations/test_cbf_qp.py::test_rows_at_several_lookahead_points_are_exact",
    "tests/cli/test_cli_packaging.py::test_mypy_sees_the_real_classes",
    "tests/cli/test_cli_packaging.py::test_python_dash_m_runs_the_command_line",
    "tests/docs/test_docs_site.py::test_site_has_a_page_and_figure_per_scenario",
    "tests/docs/test_docs_site.py::test_strict_mode_fails_on_a_broken_link",
    "tests/sim/test_carry_through_doors.py::test_door_sweep_succeeds_with_nonnegative_clearance",
    "tests/sim/test_carry_through_doors.py::test_footprint_route_passes_a_door_it_fits_through",
    "tests/sim/test_carry_through_doors.py::test_indoor_flat_rearrangement_succeeds",
    "tests/cli/test_plan_command.py::test_bench_planner_quick",
    "tests/informative/test_informative_lower_bound.py::test_bound_below_brute_force_optimum",
    "tests/informative/test_informative_lower_bound.py::test_bound_below_paths_hugging_the_wall_ends",
    "tests/informative/test_informative_lower_bound.py::test_per_step_bound_below_continuous_paths",
    "tests/informative/test_informative_lower_bound.py::test_planner_plans_never_beat_the_bound",
    "tests/informative/test_informative_optimality.py::test_tree_reaches_the_brute_force_optimum",
    "tests/informative/test_informative_soundness.py::test_default_tree_near_the_optimum_with_correlated_priors",
    "tests/world/test_hostile_inputs.py::test_junk_overrides_into_run_mission_give_a_result",
    "tests/world/test_hostile_inputs.py::test_run_writes_inside_out_whatever_the_name",
    "tests/sim/test_paper_missions.py::test_scenario_succeeds_safely",
    "tests/sim/test_paper_missions.py::test_unreachable_region_ends_with_a_reason",
    "tests/docs/test_notebook_tree_vs_refined.py::test_notebook_executes_in_quick_mode",
    "tests/docs/test_notebooks_user.py::test_notebook_executes_in_quick_mode",
    "tests/world/test_pyrobosim_worlds.py::test_a_seed_gives_one_scenario",
    "tests/world/test_pyrobosim_worlds.py::test_every_example_world_loads_onto_its_floor",
    "tests/world/test_pyrobosim_missions.py::test_test_world_moves_an_object_between_rooms",
    "tests/reactive/test_reactive_convergence.py::test_unicycle_reaches_the_goal_safely_in_random_worlds",
    "tests/reactive/test_reactive_diffeomorphism.py::test_boundaries_map_onto_disks_and_images_lie_in_model_free_space",
    "tests/reactive/test_reactive_diffeomorphism.py::test_jacobian_and_its_derivative_match_central_differences",
    "tests/reactive/test_reactive_sensing.py::test_scans_with_exact_disks_agree_with_the_old_polygon_disks_on_300_poses",
    "tests/informative/test_refine_second_start.py::test_second_start_reaches_the_bound_the_tree_path_cannot",
    "tests/informative/test_refine_plan.py::test_never_worse_than_the_tree_over_seeded_instances",
    "tests/informative/test_refine_plan.py::test_planner_bounds_are_reused_and_hold_for_refined_paths",
    "tests/informative/test_refine_plan.py::test_refine_is_exported_lazily_and_the_tree_planner_stays_light",
    "tests/bench/test_mission_benchmarks.py::test_bench_missions_quick",
    "tests/bench/test_mission_benchmarks.py::test_bench_soundness_quick",
    "tests/sim/test_paper_missions.py::test_action_log_matches_the_recorded_run",
    "tests/sim/test_sim_safety.py::test_braking_is_recorded",
    "tests/sim/test_sim_safety.py::test_monte_carlo_clearance_matches_the_trace",
    "tests/sim/test_sim_word.py::test_fix_mode_never_breaks_a_negated_grasp",
    "tests/sim/test_sim_word.py::test_fix_steps_are_letters_of_the_word_when_the_task_allows_them",
    "tests/sim/test_sim_word.py::test_random_missions_with_random_tasks_are_sound",
    "tests/sim/test_sim_word.py::test_random_missions_with_random_tasks_are_sound_many",
    "tests/sweep/test_sweep_dask.py::test_local_dask_cluster_gives_the_serial_rows",
    "tests/sweep/test_sweep_engine.py::test_serial_and_two_jobs_give_the_same_rows",
    "tests/sweep/test_sweep_random_scenarios.py::test_generated_obstacles_keep_clearance_from_everything_that_matters",
    "tests/sweep/test_sweep_random_scenarios.py::test_prior_errors_follow_the_prior_covariance",
    "tests/bench/test_ltl_benchmark.py::test_bench_ltl_quick",
    "tests/symbolic/test_symbolic_lazy.py::test_lazy_automaton_accepts_exactly_the_lassos_of_the_formula",
    "tests/symbolic/test_symbolic_ltl2ba_patterns.py::test_same_language_as_semantics",
    "tests/symbolic/test_symbolic_parser.py::test_formulas_at_the_limits_are_accepted",
    "tests/symbolic/test_symbolic_parser.py::test_nnf_shape_and_equivalence_on_all_short_lassos",
    "tests/symbolic/test_symbolic_parser.py::test_print_parses_back_to_same_ast",
    "tests/symbolic/test_symbolic_parser.py::test_simplify_nnf_is_equivalent_on_all_short_lassos",
    "tests/symbolic/test_symbolic_translate.py::test_every_degeneralisation_order_gives_the_language",
    "tests/symbolic/test_symbolic_translate.py::test_every_short_lasso_over_two_atoms",
    "tests/symbolic/test_symbolic_translate.py::test_random_formulas_agree_with_semantics",
    "tests/viz/test_viz_cli.py::test_run_writes_html_and_mcap",
    "tests/viz/test_viz_html.py::test_frames_are_thinned_to_max_frames",
    "tests/viz/test_viz_html.py::test_page_is_self_contained",
    "tests/viz/test_viz_html.py::test_viewer_in_headless_chromium",
    "tests/viz/test_viz_mcap.py::test_topics_and_schemas",
    "tests/viz/test_viz_plots.py::test_snapshot_draws_the_state_at_that_time",
    "tests/bench/test_bench_control_period.py::test_quick_control_period_benchmark",
    "tests/reactive/test_reactive_incremental.py::test_an_update_keeps_the_polygons_it_does_not_touch",
    "tests/reactive/test_reactive_incremental.py::test_incremental_update_equals_a_full_rebuild",
    "tests/reactive/test_reactive_incremental.py::test_the_controller_commands_the_same_with_the_incremental_cache",
    "tests/reactive/test_reactive_incremental.py::test_updates_in_a_non_convex_workspace_merge_with_its_pockets",
})


#: The longest test files (seconds of one core, summed over their tests from ``--junitxml`` of the whole suite on
#: two quiet cores), longest first.  ``--dist loadfile`` hands whole files to the two workers in queue order, so
#: these go first (longest processing time first): a long file handed out last would leave the other worker
#: idle while it runs.  Every other file follows in collection order.  The order changes no test's outcome.
LONGEST_FILES = (
    "tests/world/test_pyrobosim_missions.py",  # 100 s
    "tests/sim/test_sim_word.py",  # 83 s
    "tests/world/test_pyrobosim_worlds.py",  # 71 s
    "tests/sim/test_carry_through_doors.py",  # 58 s
    "tests/sim/test_team_runtime.py",  # 56 s
    "tests/docs/test_notebooks_user.py",  # 41 s
    "tests/agent/test_fix_on_every_way.py",  # 40 s
    "tests/bench/test_mission_benchmarks.py",  # 39 s
    "tests/sim/test_paper_missions.py",  # 33 s
    "tests/informative/test_chord_reach.py",  # 30 s
    "tests/sim/test_irsim_scenarios_a.py",  # 29 s
    "tests/cli/test_bench_command.py",  # 24 s
    "tests/sim/test_irsim_scenarios_b.py",  # 21 s
    "tests/informative/test_informative_maze.py",  # 21 s
    "tests/reactive/test_reactive_convergence.py",  # 21 s
    "tests/viz/test_viz_mcap.py",  # 20 s
    "tests/sim/test_sim_safety.py",  # 18 s
    "tests/formulations/test_cbf_qp.py",  # 18 s
    "tests/viz/test_viz_html.py",  # 17 s
    "tests/sim/test_irsim_world.py",  # 16 s
    "tests/agent/test_agent_world.py",  # 15 s
    "tests/informative/test_informative_lower_bound.py",  # 14 s
    "tests/bench/test_growth_benchmark.py",  # 14 s
    "tests/symbolic/test_symbolic_parser.py",  # 14 s
    "tests/informative/test_informative_geodesic.py",  # 13 s
    "tests/bench/test_refine_benchmark.py",  # 12 s
    "tests/docs/test_docs_site.py",  # 12 s
)


def pytest_configure(config: pytest.Config) -> None:
    """Keep the queue order of :func:`pytest_collection_modifyitems` under ``--dist loadfile``.

    pytest-xdist reorders whole files by their *number* of tests by default (``--loadscope-reorder``), which
    puts a file of one minute-long test behind hundreds of quick parametrised ones and so last; the suite's
    own order (longest files first) is kept instead.
    """
    if hasattr(config.option, "loadscopereorder"):
        config.option.loadscopereorder = False


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        path = item.nodeid.split("::", 1)[0]
        slow_fixture = SLOW_FIXTURES.get(path, ())
        slow_fixtures = (slow_fixture,) if isinstance(slow_fixture, str) else slow_fixture
        if item.nodeid.split("[", 1)[0] in SLOW_TESTS or any(
                name in getattr(item, "fixturenames", ()) for name in slow_fixtures):
            item.add_marker(pytest.mark.slow)
    rank = {path: k for k, path in enumerate(LONGEST_FILES)}
    # a stable sort: the longest files first, each file's tests and every other file in their own order
    items.sort(key=lambda item: rank.get(item.nodeid.split("::", 1)[0], len(rank)))


@pytest.fixture
def scenario_template():
    """:func:`scenario_template.scenario_toml`: the small table-room scenario as TOML text with slots."""
    from scenario_template import scenario_toml

    return scenario_toml

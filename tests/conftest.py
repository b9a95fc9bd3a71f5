"""Shared test configuration: headless plotting, a hypothesis profile sized for CI, the ``slow`` mark.

``python -m pytest -m "not slow"`` is the fast subset (under a minute on two cores, at least one test of
every module); the full suite (README, CI) runs everything.  Tests are slow when marked
``@pytest.mark.slow`` in their module, listed in :data:`SLOW_TESTS` (measured with ``--durations``: 0.4 s
or more, all parameters together), or when they use a module fixture that runs whole missions or builds
the site (:data:`SLOW_FIXTURES`).
"""

from __future__ import annotations

import os

import matplotlib
import pytest
from hypothesis import HealthCheck, settings

matplotlib.use("Agg")

settings.register_profile(
    "ci", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
settings.register_profile("dev", max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("ci" if os.environ.get("CI") else "dev")


#: Module fixtures that run whole missions (or the documentation build); every test using one is slow.
SLOW_FIXTURES = {
    "tests/test_missions.py": "missions",
    "tests/test_informative_optimality.py": "results",
    "tests/test_docs_site.py": "site",
    "tests/test_viz_mcap.py": "result",
    "tests/test_viz_html.py": "result",
    "tests/test_viz_plots.py": "run",
}

#: Test functions measured at 0.4 s or more (all parameters together) with ``--durations=0``.
SLOW_TESTS = frozenset({
    "tests/test_belief.py::test_filter_is_consistent_chi_square",
    "tests/test_belief.py::test_sequential_kalman_equals_batch_least_squares",
    "tests/test_bench_cli.py::test_cbf_qp_suite_reports_qpbenchmark_statistics",
    "tests/test_bench_cli.py::test_ltl_suite_rows_match_direct_translation_and_resume",
    "tests/test_bench_cli.py::test_missions_benchmark_script_quick",
    "tests/test_bench_cli.py::test_refine_and_planner_suites_write_one_row_per_trial",
    "tests/test_bench_refine.py::test_quick_refine_benchmark_writes_csv_and_markdown",
    "tests/test_cbf_qp.py::test_cvxpy_and_fast_path_match_active_set_reference",
    "tests/test_cbf_qp.py::test_daqp_fast_path_is_exact_on_random_instances",
    "tests/test_cbf_qp.py::test_daqp_fast_path_is_exact_when_the_barriers_are_infeasible",
    "tests/test_cbf_qp.py::test_fast_path_agrees_with_plain_cvxpy_clarabel",
    "tests/test_cbf_qp.py::test_fast_path_agrees_with_plain_cvxpy_clarabel_on_random_instances",
    "tests/test_cbf_qp.py::test_robot_driven_at_an_obstacle_never_touches_it",
    "tests/test_cbf_qp.py::test_rows_at_several_lookahead_points_are_exact",
    "tests/test_cli_packaging.py::test_mypy_sees_the_real_classes",
    "tests/test_cli_packaging.py::test_python_dash_m_runs_the_command_line",
    "tests/test_docs_site.py::test_site_has_a_page_and_figure_per_scenario",
    "tests/test_docs_site.py::test_strict_mode_fails_on_a_broken_link",
    "tests/test_indoor_doors.py::test_door_sweep_succeeds_with_nonnegative_clearance",
    "tests/test_indoor_doors.py::test_footprint_route_passes_a_door_it_fits_through",
    "tests/test_indoor_doors.py::test_indoor_flat_rearrangement_succeeds",
    "tests/test_informative_cli.py::test_bench_planner_quick",
    "tests/test_informative_lower_bound.py::test_bound_below_brute_force_optimum",
    "tests/test_informative_lower_bound.py::test_bound_below_paths_hugging_the_wall_ends",
    "tests/test_informative_lower_bound.py::test_per_step_bound_below_continuous_paths",
    "tests/test_informative_lower_bound.py::test_planner_plans_never_beat_the_bound",
    "tests/test_informative_optimality.py::test_tree_reaches_the_brute_force_optimum",
    "tests/test_informative_soundness.py::test_default_tree_near_the_optimum_with_correlated_priors",
    "tests/test_inputs_hostile.py::test_junk_overrides_into_run_mission_give_a_result",
    "tests/test_inputs_hostile.py::test_run_writes_inside_out_whatever_the_name",
    "tests/test_missions.py::test_scenario_succeeds_safely",
    "tests/test_missions.py::test_unreachable_region_ends_with_a_reason",
    "tests/test_notebook_tree_vs_refined.py::test_notebook_executes_in_quick_mode",
    "tests/test_notebooks_user.py::test_notebook_executes_in_quick_mode",
    "tests/test_pyrobosim_worlds.py::test_a_seed_gives_one_scenario",
    "tests/test_pyrobosim_worlds.py::test_every_example_world_loads_onto_its_floor",
    "tests/test_pyrobosim_worlds.py::test_test_world_moves_an_object_between_rooms",
    "tests/test_bench_control_period.py::test_quick_control_period_benchmark",
    "tests/test_reactive_convergence.py::test_unicycle_reaches_the_goal_safely_in_random_worlds",
    "tests/test_reactive_diffeomorphism.py::test_boundaries_map_onto_disks_and_images_lie_in_model_free_space",
    "tests/test_reactive_diffeomorphism.py::test_jacobian_and_its_derivative_match_central_differences",
    "tests/test_reactive_incremental.py::test_an_update_keeps_the_polygons_it_does_not_touch",
    "tests/test_reactive_incremental.py::test_incremental_update_equals_a_full_rebuild",
    "tests/test_reactive_incremental.py::test_the_controller_commands_the_same_with_the_incremental_cache",
    "tests/test_reactive_incremental.py::test_updates_in_a_non_convex_workspace_merge_with_its_pockets",
    "tests/test_reactive_sensing.py::test_scans_with_exact_disks_agree_with_the_old_polygon_disks_on_300_poses",
    "tests/test_refine_paths.py::test_second_start_reaches_the_bound_the_tree_path_cannot",
    "tests/test_refine_plan.py::test_never_worse_than_the_tree_over_seeded_instances",
    "tests/test_refine_plan.py::test_planner_bounds_are_reused_and_hold_for_refined_paths",
    "tests/test_refine_plan.py::test_refine_is_exported_lazily_and_the_tree_planner_stays_light",
    "tests/test_sim_bench.py::test_bench_missions_quick",
    "tests/test_sim_bench.py::test_bench_soundness_quick",
    "tests/test_sim_regression.py::test_action_log_matches_the_recorded_run",
    "tests/test_sim_safety.py::test_braking_is_recorded",
    "tests/test_sim_safety.py::test_monte_carlo_clearance_matches_the_trace",
    "tests/test_sim_word.py::test_fix_mode_never_breaks_a_negated_grasp",
    "tests/test_sim_word.py::test_fix_steps_are_letters_of_the_word_when_the_task_allows_them",
    "tests/test_sim_word.py::test_random_missions_with_random_tasks_are_sound",
    "tests/test_sim_word.py::test_random_missions_with_random_tasks_are_sound_many",
    "tests/test_sweep_dask.py::test_local_dask_cluster_gives_the_serial_rows",
    "tests/test_sweep_engine.py::test_serial_and_two_jobs_give_the_same_rows",
    "tests/test_sweep_random_scenarios.py::test_generated_obstacles_keep_clearance_from_everything_that_matters",
    "tests/test_sweep_random_scenarios.py::test_prior_errors_follow_the_prior_covariance",
    "tests/test_symbolic_bench.py::test_bench_ltl_quick",
    "tests/test_symbolic_lazy.py::test_lazy_automaton_accepts_exactly_the_lassos_of_the_formula",
    "tests/test_symbolic_ltl2ba_patterns.py::test_same_language_as_semantics",
    "tests/test_symbolic_parser.py::test_formulas_at_the_limits_are_accepted",
    "tests/test_symbolic_parser.py::test_nnf_shape_and_equivalence_on_all_short_lassos",
    "tests/test_symbolic_parser.py::test_print_parses_back_to_same_ast",
    "tests/test_symbolic_parser.py::test_simplify_nnf_is_equivalent_on_all_short_lassos",
    "tests/test_symbolic_translate.py::test_every_degeneralisation_order_gives_the_language",
    "tests/test_symbolic_translate.py::test_every_short_lasso_over_two_atoms",
    "tests/test_symbolic_translate.py::test_random_formulas_agree_with_semantics",
    "tests/test_viz_cli.py::test_run_writes_html_and_mcap",
    "tests/test_viz_html.py::test_frames_are_thinned_to_max_frames",
    "tests/test_viz_html.py::test_page_is_self_contained",
    "tests/test_viz_html.py::test_viewer_in_headless_chromium",
    "tests/test_viz_mcap.py::test_topics_and_schemas",
    "tests/test_viz_plots.py::test_snapshot_draws_the_state_at_that_time",
})


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        path = item.nodeid.split("::", 1)[0]
        slow_fixture = SLOW_FIXTURES.get(path)
        if item.nodeid.split("[", 1)[0] in SLOW_TESTS or (
                slow_fixture is not None and slow_fixture in getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.slow)

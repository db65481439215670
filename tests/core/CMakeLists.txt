apsis_add_test(apsis_core_dynamics_test SOURCES dynamics_test.cpp LIBS apsis::core)
apsis_add_test(apsis_core_table1_test SOURCES table1_test.cpp LIBS apsis::core)
# White-box: also reaches the phase engine in core/src.
apsis_add_test(apsis_core_planner_test SOURCES planner_test.cpp LIBS apsis::core)
target_include_directories(apsis_core_planner_test PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
apsis_add_test(apsis_core_fit_test SOURCES fit_test.cpp LIBS apsis::core)
apsis_add_test(apsis_core_guidance_test SOURCES guidance_test.cpp LIBS apsis::core)
apsis_add_test(apsis_core_cartesian_crosscheck_test SOURCES cartesian_crosscheck_test.cpp LIBS apsis::core Boost::boost)

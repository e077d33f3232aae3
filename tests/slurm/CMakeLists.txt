# slurm/cluster_test: starts munged, slurmctld and slurmd on 127.0.0.1 (config
# in a temporary folder, every daemon stopped by its pid at the end) and runs
# the render array, the eval array + merge and a requeued training job of
# scripts/slurm against the unsharded runs. Exit 77 (skipped) without slurm-wlm.
add_test(NAME slurm/cluster_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster_test.sh $<TARGET_FILE:rbpsim>
                 ${PROJECT_SOURCE_DIR}
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(slurm/cluster_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 1800 PROCESSORS 2
                     ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)

# hdz batch (scripts/hdz_batch.py): Python tests of whole studies of tiny runs, each a ctest test
# (label test_batch; about 40 s in all at two threads). The report's figure needs matplotlib:
# Debian's python3 has it (./hdz setup installs it) where the first python3 on PATH may not; the
# figure's checks are skipped without it, the rest runs on any Python from 3.11 (tomllib).
find_program(HDZ_PYTHON3_ON_PATH NAMES python3)
set(HDZ_BATCH_PYTHON "")
foreach(py ${HDZ_PYTHON3_ON_PATH} /usr/bin/python3)
  if(NOT HDZ_BATCH_PYTHON AND EXISTS "${py}")
    execute_process(COMMAND ${py} -c "import tomllib, matplotlib" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
    if(rc EQUAL 0)
      set(HDZ_BATCH_PYTHON ${py})
    endif()
  endif()
endforeach()
if(NOT HDZ_BATCH_PYTHON)
  set(HDZ_BATCH_PYTHON ${HDZ_PYTHON3_ON_PATH})
endif()
if(NOT HDZ_BATCH_PYTHON)
  message(WARNING "hdz: no python3: the hdz batch tests are not registered")
  return()
endif()
foreach(t small_study_completes_with_report kill_and_restart sigterm_checkpoints_the_runs_and_a_rerun_resumes_them
          failing_run_is_reported_and_the_others_complete
          seed_study_reports_means_with_intervals t_quantiles malformed_study_gets_one_error_line
          ranges_and_names cases_set_only_their_keys mpi_ranks_share_the_runs slurm_script project_studies_validate)
  add_test(NAME Batch.${t}
           COMMAND ${HDZ_BATCH_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_batch.py --driver $<TARGET_FILE:hdz_driver>
                   Batch.test_${t})
  set_tests_properties(Batch.${t} PROPERTIES LABELS test_batch TIMEOUT 300)
endforeach()

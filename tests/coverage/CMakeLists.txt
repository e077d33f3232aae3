foreach(name point_set_test shape_coverage_test conditions_test trend_test breaking_point_test preview_test
             breaking_axes_test)
  rbpsim_add_test(NAME coverage/${name} SRCS ${name}.cc LINK_LIBS rbpsim_coverage)
endforeach()

# Runs the rbpsim binary (exit codes, output files).
if(TARGET rbpsim)
  rbpsim_add_test(NAME coverage/cli_test SRCS cli_test.cc LINK_LIBS rbpsim_coverage nlohmann_json::nlohmann_json)
  target_compile_definitions(coverage_cli_test PRIVATE RBPSIM_BINARY="$<TARGET_FILE:rbpsim>")
  add_dependencies(coverage_cli_test rbpsim)
endif()

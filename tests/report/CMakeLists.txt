foreach(name records_io_test metrics_json_test html_report_test train_report_test
             compare_report_test)
  rbpsim_add_test(NAME report/${name} SRCS ${name}.cc LINK_LIBS rbpsim_report)
endforeach()
# `rbpsim report` end to end (the binary has the command whenever rbpsim_report is built).
rbpsim_add_test(NAME report/report_command_test SRCS report_command_test.cc
                LINK_LIBS rbpsim_report)
target_compile_definitions(report_report_command_test PRIVATE RBPSIM_BINARY="$<TARGET_FILE:rbpsim>")
add_dependencies(report_report_command_test rbpsim)

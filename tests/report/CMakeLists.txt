foreach(name records_io_test metrics_json_test html_report_test)
  rbpsim_add_test(NAME report/${name} SRCS ${name}.cc LINK_LIBS rbpsim_report)
endforeach()

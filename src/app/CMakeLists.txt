# The rbpsim binary. Each module contributes its commands (cmd_<name>.cc);
# a command's file is built only when its module is part of the build.
set(APP_SRCS main.cc cmd_info.cc)
set(APP_LIBS rbpsim_core CLI11::CLI11 TBB::tbb)

add_executable(rbpsim ${APP_SRCS})
target_link_libraries(rbpsim PRIVATE ${APP_LIBS} rbpsim_warnings)
target_include_directories(rbpsim PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(rbpsim PRIVATE RBPSIM_VERSION="${PROJECT_VERSION}")

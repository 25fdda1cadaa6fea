# paper-tables: the simulation of the report's 5.1 (Tables 1 and 2) on libvs.
add_executable(paper-tables paper_tables.c)
target_compile_options(paper-tables PRIVATE ${HANDEYE_WARN})
target_link_libraries(paper-tables PRIVATE vs m)

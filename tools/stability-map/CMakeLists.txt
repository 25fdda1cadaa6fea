# stability-map: the local stability maps of 4.1 / Figure 5 as CSV (plotted by tools/handeye).
add_executable(stability-map stability_map.c stab2d_check.c)
target_compile_options(stability-map PRIVATE ${HANDEYE_WARN})
target_link_libraries(stability-map PRIVATE vs m)
# stability-margin: the offline stability margin of a true/assumed camera pair ('tools/handeye
# stability --cameras FILE').
add_executable(stability-margin stability_margin.c)
target_compile_options(stability-margin PRIVATE ${HANDEYE_WARN})
target_link_libraries(stability-margin PRIVATE vs hecommon m)

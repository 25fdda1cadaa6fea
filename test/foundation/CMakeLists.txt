# Foundation tests: message validation (unit, also under the sanitizer build), lcm-spy headless
# and the network-namespace helper (integration).
handeye_check_test(NAME test_validate SOURCES test_validate.c LIBS hecommon TIMEOUT 120)
# The decoders' allocations are measured through a malloc wrapper (see test_validate.c).
target_link_options(test_validate PRIVATE -Wl,--wrap=malloc)

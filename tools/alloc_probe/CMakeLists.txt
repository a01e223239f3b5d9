# The heap-allocation probe the tests preload into the processes (rhid_alloc_probe.c). Not linked
# into anything: a process finds it at run time only when it was preloaded.
add_library(rhid_alloc_probe SHARED rhid_alloc_probe.c)
set_target_properties(rhid_alloc_probe PROPERTIES C_VISIBILITY_PRESET default)
target_compile_options(rhid_alloc_probe PRIVATE -fno-builtin -Wall -Wextra $<$<BOOL:${RHID_WERROR}>:-Werror>)

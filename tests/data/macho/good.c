/* The Mach-O fixture of the packager's tests (build/src/macho.rs): one exported function
   named like an FMI one, one hidden helper. */
static int helper(int x) { return 3 * x; }

__attribute__((visibility("default"))) int fmi2GetVersionFixture(int x) { return helper(x) + 1; }

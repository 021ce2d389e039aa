/* ctest-link: static */
/*
 * The safe-write path with named temporaries only, as on systems without
 * O_TMPFILE: the unit (src/io/safe_file.c) compiled into this test so, and
 * test_file.c's cases run against it. Here a killed writer may leave its
 * temporary ".NAME.XXXXXX.tmp" beside the target, never a part of the
 * target; every other case is the same.
 */
#define TD_SAFE_FILE_NAMED_ONLY 1
#include "test_file.c"
#include "../src/io/c_locale.c"
#include "../src/io/safe_file.c"

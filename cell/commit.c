/* commit.c -- the source commit the program was built from (`git describe --always
 * --dirty`, "unknown" outside a git tree), written into every output as the root attribute
 * `commit` so that a study's report names the code behind each of its numbers.  The value
 * comes from $(BUILD)/commit.h, which the Makefile rewrites only when it changes, so that
 * only this file is rebuilt after a commit. */
#include "cell.h"
#include "commit.h"

const char *cell_commit(void) { return CELLWORK_COMMIT; }

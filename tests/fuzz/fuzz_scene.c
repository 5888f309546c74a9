/* fuzz_scene.c -- libFuzzer target: the scene parser (issue 13; `make fuzz`).
 *
 * The input is a scene file, except that lines beginning with "%set " are taken out of it
 * and handed to the parser as --set overrides (the command line's other way in).  The
 * parser must accept or refuse every input: a refusal is one message and a non-zero
 * return, never a crash, a sanitizer report, a hang or unbounded memory.  An accepted
 * scene is also walked (every effective key, every stage definition), as the run does. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cell.h"
#include "stage.h"

static char path[64];

static int count_key(const char *section, const char *key, const char *value, void *ctx)
{
  (void)section;
  (void)key;
  (void)value;
  (*(int *)ctx)++;
  return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t n)
{
  if (!path[0]) {
    snprintf(path, sizeof path, "/tmp/cw_fuzz_scene_%ld.ini", (long)getpid());
  }
  char *text = malloc(n + 1), *scene = malloc(n + 1);
  char **sets = calloc(n / 6 + 2, sizeof *sets);
  if (!text || !scene || !sets) abort();
  memcpy(text, data, n);
  text[n] = 0;
  size_t len = 0;
  int nsets = 0;
  for (char *line = text, *next; line < text + n; line = next) {
    char *nl = memchr(line, '\n', (size_t)(text + n - line));
    next = nl ? nl + 1 : text + n;
    size_t ll = (size_t)(next - line);
    if (ll > 5 && !memcmp(line, "%set ", 5) && memchr(line, 0, ll) == NULL) {
      if (nl) *nl = 0;
      sets[nsets++] = line + 5;
    } else {
      memcpy(scene + len, line, ll);
      len += ll;
    }
  }
  FILE *f = fopen(path, "wb");
  if (!f || fwrite(scene, 1, len, f) != len || fclose(f)) abort();
  cell_scene sc;
  if (cell_scene_load(&sc, path, nsets, sets) == 0) {
    int keys = 0;
    cell_scene_foreach(&sc, count_key, &keys);
    cell_stage_def def;
    for (int i = 0; i < sc.n_stages; i++) cell_stage_define(&sc, sc.stages[i], &def);
  }
  free(text);
  free(scene);
  free(sets);
  return 0;
}

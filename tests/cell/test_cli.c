/* test_cli.c -- the command line end to end: bin/cellwork run as a separate process.
 *
 * The binary is $CELLWORK_BIN (default bin/cellwork); run from the project root (the
 * scenes are found by relative paths).  Each command is started with posix_spawn (an
 * argument vector, never a shell string), stdout and stderr are captured through pipes,
 * and every command has a deadline: a command that hangs is killed (SIGKILL to its
 * process group) and fails the test instead of blocking it.  Each test gets a fresh
 * mkdtemp directory, removed afterwards.
 *
 * Covered: every bad scene of tests/scenes/bad (exit 2, its message with file, line and
 * key, nothing on stdout, no file written); bad overrides, arguments and restarts (exit
 * 2, nothing written); scenes without end (/dev/zero, a stream without a line end: exit
 * 2 at once); `mesh` (a Gmsh 4.1 file); a tiny real run read back with `info --json`
 * (checked with /usr/bin/python3's json), `history --csv` and `profile --csv`;
 * a restart (--from); an interrupted run (SIGTERM after the first stage: exit 130 and a
 * readable file holding that stage); `version` and `keys`.
 *
 * Silent on success; a failure prints the command, what was expected, and the exit
 * status, stdout and stderr that came.
 */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <setjmp.h>
#include <cmocka.h>

#include <hdf5.h>

#include "cell.h"

extern char **environ;

#define PY "/usr/bin/python3"
#define SCENES "tests/scenes"
#define BAD_DIR SCENES "/bad"
#define MINIMAL SCENES "/minimal.ini"
#define SHOW_MAX 6000 /* characters of stdout / stderr shown in a failure */

static const char *bin(void)
{
  const char *b = getenv("CELLWORK_BIN");
  return b && *b ? b : "bin/cellwork";
}

static double now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- a process ------------------------------------------------------------------------- */

#define MAX_ARGS 48

typedef struct {
  char *data;
  size_t len, cap;
} buffer;

static void buf_add(buffer *b, const char *s, size_t n)
{
  if (b->len + n + 1 > b->cap) {
    size_t cap = 2 * (b->len + n + 1) + 256;
    char *d = realloc(b->data, cap);
    assert_non_null(d);
    b->data = d;
    b->cap = cap;
  }
  memcpy(b->data + b->len, s, n);
  b->len += n;
  b->data[b->len] = '\0';
}

/* One command and its outcome. */
typedef struct {
  const char *argv[MAX_ARGS + 1];
  int argc;
  /* how to run it */
  const char *input;     /* written to stdin; NULL: stdin is /dev/null */
  double timeout;        /* seconds from the start (0: 30 s) */
  const char *trigger;   /* when this text appears on stderr, send trigger_sig ... */
  int trigger_stdout;    /* ... on stdout instead (the --monitor lines) */
  int trigger_sig;
  double after_trigger;  /* ... and allow at most this many seconds more (0: 5 s) */
  void (*on_trigger)(void *); /* if set, called at the trigger instead of the signal */
  void *trigger_ctx;
  double signal_at;      /* > 0: send trigger_sig this many seconds after the start */
  double trigger_delay;  /* > 0: the trigger text sends trigger_sig this much later */
  double start_after;    /* cmd_run_all: start this many seconds after the others */
  /* what came */
  buffer out, err;
  int started;           /* posix_spawn succeeded */
  int spawn_errno;
  int exited, status;    /* exited normally with this status */
  int signo;             /* killed by this signal (0: not) */
  int timed_out;         /* killed by us at the deadline */
  int triggered;         /* the signal was sent */
  double seconds;        /* from start to exit */
  double trigger_at;     /* when the signal was sent, from the start */
  int bad;               /* a check failed */
  /* while it runs */
  pid_t pid;
  int running, fo, fe, fi;
  size_t in_len, in_off;
  double t0, deadline;
} cmd;

static void cmd_init(cmd *c)
{
  memset(c, 0, sizeof *c);
  c->fo = c->fe = c->fi = -1;
}

static void cmd_free(cmd *c)
{
  free(c->out.data);
  free(c->err.data);
  c->out = (buffer){0};
  c->err = (buffer){0};
}

static void cmd_arg(cmd *c, const char *a)
{
  assert_true(c->argc < MAX_ARGS);
  c->argv[c->argc++] = a;
  c->argv[c->argc] = NULL;
}

#if defined(__GNUC__)
#define SENTINEL __attribute__((sentinel))
#else
#define SENTINEL
#endif

/* Append the arguments (up to a NULL). */
SENTINEL static void cmd_args(cmd *c, ...)
{
  va_list ap;
  va_start(ap, c);
  const char *a;
  while ((a = va_arg(ap, const char *))) cmd_arg(c, a);
  va_end(ap);
}

static const char *out_of(const cmd *c) { return c->out.data ? c->out.data : ""; }
static const char *err_of(const cmd *c) { return c->err.data ? c->err.data : ""; }

static void set_cloexec(int fd)
{
  int fl = fcntl(fd, F_GETFD);
  if (fl >= 0) fcntl(fd, F_SETFD, fl | FD_CLOEXEC);
}

static void close_fd(int *fd)
{
  if (*fd >= 0) close(*fd);
  *fd = -1;
}

/* Start c->argv: a default signal disposition and an empty signal mask, its own process
 * group, stdin from c->input or /dev/null, stdout and stderr into pipes. */
static void cmd_start(cmd *c)
{
  int po[2], pe[2], pi[2] = {-1, -1};
  assert_int_equal(pipe(po), 0);
  assert_int_equal(pipe(pe), 0);
  if (c->input) assert_int_equal(pipe(pi), 0);
  for (int k = 0; k < 2; k++) {
    set_cloexec(po[k]);
    set_cloexec(pe[k]);
    if (c->input) set_cloexec(pi[k]);
  }
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  if (c->input)
    posix_spawn_file_actions_adddup2(&fa, pi[0], 0);
  else
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&fa, po[1], 1);
  posix_spawn_file_actions_adddup2(&fa, pe[1], 2);

  posix_spawnattr_t at;
  posix_spawnattr_init(&at);
  sigset_t none, dflt;
  sigemptyset(&none);
  sigemptyset(&dflt);
  sigaddset(&dflt, SIGPIPE);
  sigaddset(&dflt, SIGINT);
  sigaddset(&dflt, SIGTERM);
  posix_spawnattr_setsigmask(&at, &none);
  posix_spawnattr_setsigdefault(&at, &dflt);
  posix_spawnattr_setpgroup(&at, 0);
  posix_spawnattr_setflags(&at, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF |
                           POSIX_SPAWN_SETPGROUP);
  buf_add(&c->out, "", 0);
  buf_add(&c->err, "", 0);
  c->t0 = now();
  c->deadline = c->t0 + (c->timeout > 0 ? c->timeout : 30);
  int rc = posix_spawnp(&c->pid, c->argv[0], &fa, &at, (char *const *)c->argv, environ);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&at);
  close(po[1]);
  close(pe[1]);
  if (c->input) close(pi[0]);
  c->fo = po[0];
  c->fe = pe[0];
  c->fi = c->input ? pi[1] : -1;
  if (rc != 0) {
    c->spawn_errno = rc;
    close_fd(&c->fo);
    close_fd(&c->fe);
    close_fd(&c->fi);
    return;
  }
  c->started = c->running = 1;
  c->in_len = c->input ? strlen(c->input) : 0;
  c->in_off = 0;
  if (c->fi >= 0) {
    fcntl(c->fi, F_SETFL, fcntl(c->fi, F_GETFL) | O_NONBLOCK);
    if (c->in_len == 0) close_fd(&c->fi);
  }
}

/* The deadline has come: kill the command's process group, stop reading. */
static void cmd_kill(cmd *c)
{
  kill(-c->pid, SIGKILL);
  kill(c->pid, SIGKILL);
  c->timed_out = 1;
  close_fd(&c->fo);
  close_fd(&c->fe);
  close_fd(&c->fi);
}

/* Reap c if it has exited (pipes closed); returns 1 when it has. */
static int cmd_reap(cmd *c)
{
  int st = 0;
  pid_t w = waitpid(c->pid, &st, c->timed_out ? 0 : WNOHANG);
  if (w != c->pid) return 0;
  c->running = 0;
  c->seconds = now() - c->t0;
  if (WIFEXITED(st)) {
    c->exited = 1;
    c->status = WEXITSTATUS(st);
  } else if (WIFSIGNALED(st)) {
    c->signo = WTERMSIG(st);
  }
  return 1;
}

static int max_jobs(void)
{
  long n = sysconf(_SC_NPROCESSORS_ONLN);
  return n < 2 ? 2 : n > 8 ? 8 : (int)n;
}

/* Run the commands to completion (or to their deadlines), up to max_jobs() at a time. */
static void cmd_run_all(cmd *const *cs, int n)
{
  enum { MAXJ = 8 };
  cmd *run[MAXJ];
  int nrun = 0, next = 0;
  const int jobs = max_jobs();
  const double t_all = now();
  while (next < n || nrun > 0) {
    while (next < n && nrun < jobs && now() - t_all >= cs[next]->start_after) {
      cmd_start(cs[next]);
      if (cs[next]->running) run[nrun++] = cs[next];
      next++;
    }
    struct pollfd fds[3 * MAXJ];
    cmd *owner[3 * MAXJ];
    int kind[3 * MAXJ], nf = 0, reaping = 0;
    double t = now(), wake = t + 0.1;
    if (next < n && cs[next]->start_after > 0 && t_all + cs[next]->start_after < wake)
      wake = t_all + cs[next]->start_after;
    for (int i = 0; i < nrun; i++) {
      cmd *c = run[i];
      if (t >= c->deadline && !c->timed_out) cmd_kill(c);
      if (c->signal_at > 0 && !c->triggered && t - c->t0 >= c->signal_at) {
        kill(c->pid, c->trigger_sig);
        c->triggered = 1;
        c->trigger_at = t - c->t0;
        double d = now() + (c->after_trigger > 0 ? c->after_trigger : 5);
        if (d < c->deadline) c->deadline = d;
      }
      if (c->deadline < wake) wake = c->deadline;
      if (c->fo >= 0) { owner[nf] = c; kind[nf] = 1; fds[nf++] = (struct pollfd){.fd = c->fo, .events = POLLIN}; }
      if (c->fe >= 0) { owner[nf] = c; kind[nf] = 2; fds[nf++] = (struct pollfd){.fd = c->fe, .events = POLLIN}; }
      if (c->fi >= 0) { owner[nf] = c; kind[nf] = 0; fds[nf++] = (struct pollfd){.fd = c->fi, .events = POLLOUT}; }
      if (c->fo < 0 && c->fe < 0) reaping = 1;
    }
    int ms = reaping ? 2 : (int)((wake - t) * 1000) + 1;
    if (ms < 0) ms = 0;
    if (ms > 100) ms = 100;
    int got = poll(fds, (nfds_t)nf, ms);
    if (got < 0 && errno != EINTR) {
      print_error("poll: %s\n", strerror(errno));
      fail();
    }
    for (int k = 0; got > 0 && k < nf; k++) {
      cmd *c = owner[k];
      if (!(fds[k].revents & (POLLIN | POLLOUT | POLLHUP | POLLERR | POLLNVAL))) continue;
      char chunk[8192];
      if (kind[k] == 0) {
        if (c->fi < 0) continue;
        ssize_t w = write(c->fi, c->input + c->in_off, c->in_len - c->in_off);
        if (w > 0) c->in_off += (size_t)w;
        if ((w < 0 && errno != EAGAIN && errno != EINTR) || c->in_off == c->in_len)
          close_fd(&c->fi);
        continue;
      }
      int *fd = kind[k] == 1 ? &c->fo : &c->fe;
      if (*fd < 0) continue;
      ssize_t r = read(*fd, chunk, sizeof chunk);
      if (r > 0) buf_add(kind[k] == 1 ? &c->out : &c->err, chunk, (size_t)r);
      else if (r == 0 || errno != EINTR) close_fd(fd);
      const int watched = kind[k] == (c->trigger_stdout ? 1 : 2);
      const char *seen = c->trigger_stdout ? out_of(c) : err_of(c);
      if (watched && c->trigger && !c->triggered && strstr(seen, c->trigger) &&
          c->trigger_delay > 0) {
        /* the text schedules the signal (signal_at) rather than sending it */
        c->signal_at = now() - c->t0 + c->trigger_delay;
        c->trigger = NULL;
      } else if (watched && c->trigger && !c->triggered && strstr(seen, c->trigger)) {
        if (c->on_trigger) c->on_trigger(c->trigger_ctx);
        else kill(c->pid, c->trigger_sig);
        c->triggered = 1;
        c->trigger_at = now() - c->t0;
        double d = now() + (c->after_trigger > 0 ? c->after_trigger : 5);
        if (d < c->deadline) c->deadline = d;
      }
    }
    for (int i = 0; i < nrun;) {
      cmd *c = run[i];
      if (c->fo < 0 && c->fe < 0) close_fd(&c->fi);
      if (c->fo < 0 && c->fe < 0 && cmd_reap(c)) {
        run[i] = run[--nrun];
        continue;
      }
      i++;
    }
  }
}

static void cmd_run(cmd *c)
{
  cmd_run_all(&c, 1);
}

/* ---- checks and the failure report ---------------------------------------------------- */

static void print_quoted(const char *a)
{
  int plain = *a != '\0';
  for (const char *p = a; *p; p++)
    if (!strchr("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-+=./:,@%", *p))
      plain = 0;
  if (plain) {
    print_error("%s", a);
    return;
  }
  print_error("'");
  for (const char *p = a; *p; p++) {
    if (*p == '\'') print_error("'\\''");
    else print_error("%c", *p);
  }
  print_error("'");
}

static void print_command(const cmd *c)
{
  print_error("command:");
  for (int i = 0; i < c->argc; i++) {
    print_error(" ");
    print_quoted(c->argv[i]);
  }
  print_error("\n");
}

static void print_stream(const char *name, const char *s)
{
  size_t n = strlen(s);
  if (n == 0) {
    print_error("%s: (empty)\n", name);
    return;
  }
  print_error("%s (%zu bytes):\n", name, n);
  if (n > SHOW_MAX) print_error("%.*s\n[... %zu more bytes]\n", SHOW_MAX, s, n - SHOW_MAX);
  else print_error("%s%s", s, s[n - 1] == '\n' ? "" : "\n[no final newline]\n");
}

/* A check on c: when cond is false, print the command once, then what was expected. */
static void expect(cmd *c, int cond, const char *fmt, ...)
{
  if (cond) return;
  if (!c->bad) print_command(c);
  c->bad = 1;
  char msg[2048];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  print_error("  expected: %s\n", msg);
}

static void describe_outcome(const cmd *c)
{
  if (!c->started)
    print_error("actual: could not start: %s\n", strerror(c->spawn_errno));
  else if (c->timed_out)
    print_error("actual: still running after %.1f s: killed\n", c->seconds);
  else if (c->exited)
    print_error("actual: exit status %d after %.2f s\n", c->status, c->seconds);
  else
    print_error("actual: killed by signal %d (%s) after %.2f s\n", c->signo,
                strsignal(c->signo), c->seconds);
  if (c->triggered) print_error("(signal %d sent at %.2f s)\n", c->trigger_sig, c->trigger_at);
  print_stream("stdout", out_of(c));
  print_stream("stderr", err_of(c));
}

/* After the checks: on any failure, the outcome, and fail the test. */
static void finish(cmd *c)
{
  if (!c->bad) return;
  describe_outcome(c);
  cmd_free(c);
  fail();
}

static void expect_status(cmd *c, int status)
{
  expect(c, c->started && !c->timed_out && c->exited && c->status == status,
         "exit status %d", status);
}

static void expect_err_has(cmd *c, const char *s)
{
  expect(c, strstr(err_of(c), s) != NULL, "stderr containing \"%s\"", s);
}

static void expect_out_empty(cmd *c)
{
  expect(c, out_of(c)[0] == '\0', "nothing on stdout");
}

static int count_lines(const char *s)
{
  int n = 0;
  for (; *s; s++)
    if (*s == '\n') n++;
  return n;
}

/* ---- temporary directories ------------------------------------------------------------- */

typedef struct {
  const char *scene; /* a bad scene (the bad-scene tests), else NULL */
  char dir[64];
  int owned;         /* allocated by setup */
  cmd c;             /* the bad-scene run (run by the group's setup, all at once) */
  char out[128];
} tcase;

static int setup(void **state)
{
  tcase *t = *state;
  if (!t) {
    t = calloc(1, sizeof *t);
    if (!t) return -1;
    t->owned = 1;
    *state = t;
  }
  snprintf(t->dir, sizeof t->dir, "/tmp/cellwork_cli_XXXXXX");
  return mkdtemp(t->dir) ? 0 : -1;
}

static int rm_entry(const char *path, const struct stat *sb, int flag, struct FTW *ftw)
{
  (void)sb;
  (void)flag;
  (void)ftw;
  return remove(path);
}

static void rm_tree(const char *dir)
{
  if (dir[0]) nftw(dir, rm_entry, 16, FTW_DEPTH | FTW_PHYS);
}

static int teardown(void **state)
{
  tcase *t = *state;
  if (!t) return 0;
  rm_tree(t->dir);
  t->dir[0] = '\0';
  if (t->owned) {
    free(t);
    *state = NULL;
  }
  return 0;
}

static void path_in(const char *dir, const char *name, char *buf, size_t n)
{
  int k = snprintf(buf, n, "%s/%s", dir, name);
  assert_true(k > 0 && (size_t)k < n);
}

/* The names in dir, space separated ("" when empty). */
static void dir_list(const char *dir, char *buf, size_t n)
{
  buf[0] = '\0';
  DIR *d = opendir(dir);
  if (!d) {
    snprintf(buf, n, "(cannot open %s)", dir);
    return;
  }
  struct dirent *e;
  size_t len = 0;
  while ((e = readdir(d))) {
    if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
    int k = snprintf(buf + len, n - len, "%s%s", len ? " " : "", e->d_name);
    if (k < 0 || (size_t)k >= n - len) break;
    len += (size_t)k;
  }
  closedir(d);
}

/* Nothing may have been written into dir (neither OUT.h5 nor OUT.xdmf, nor anything). */
static void expect_dir_empty(cmd *c, const char *dir)
{
  char names[1024];
  dir_list(dir, names, sizeof names);
  expect(c, names[0] == '\0', "no file written into %s, found: %s", dir, names);
}

static long file_size(const char *path)
{
  struct stat sb;
  return stat(path, &sb) ? -1 : (long)sb.st_size;
}

/* The whole file (NUL-terminated), or NULL. */
static char *read_all(const char *path, size_t *n)
{
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  buffer b = {0};
  char chunk[8192];
  size_t r;
  while ((r = fread(chunk, 1, sizeof chunk, f)) > 0) buf_add(&b, chunk, r);
  fclose(f);
  buf_add(&b, "", 0);
  if (n) *n = b.len;
  return b.data;
}

static void copy_file(const char *from, const char *to)
{
  size_t n;
  char *d = read_all(from, &n);
  assert_non_null(d);
  FILE *f = fopen(to, "wb");
  assert_non_null(f);
  assert_int_equal(fwrite(d, 1, n, f), n);
  assert_int_equal(fclose(f), 0);
  free(d);
}

/* ---- the tiny real run (shared by the read-back tests) --------------------------------- */

/* minimal.ini at N = 12, compacted to RD 0.80, compaction only: about 0.2 s. */
#define TINY_SETS "--set", "geometry.hoop_elements=12", "--set", "compaction.rd=0.80"
#define TINY_RD 0.80
/* compaction lands on its target RD to 1e-6 absolute (landing_tol in cell/solver_opts.c, SPEC 6),
 * plus the rounding of the comparison */
#define RD_TOL (1e-6 + 1e-12)

static struct {
  int tried, ok;
  char dir[64], out[128];
} tiny;

static void tiny_cleanup(void)
{
  rm_tree(tiny.dir);
}

/* The output of the tiny run, made on first use; a failed run fails every user. */
static const char *tiny_run(void)
{
  if (!tiny.tried) {
    tiny.tried = 1;
    snprintf(tiny.dir, sizeof tiny.dir, "/tmp/cellwork_cli_run_XXXXXX");
    if (!mkdtemp(tiny.dir)) {
      tiny.dir[0] = '\0';
      print_error("mkdtemp: %s\n", strerror(errno));
      fail();
    }
    path_in(tiny.dir, "out.h5", tiny.out, sizeof tiny.out);
    cmd c;
    cmd_init(&c);
    cmd_args(&c, bin(), "run", MINIMAL, "-o", tiny.out, TINY_SETS, "--set",
             "run.stages=compaction", "--quiet", (char *)NULL);
    c.timeout = 30;
    cmd_run(&c);
    expect_status(&c, CELL_EXIT_OK);
    expect_out_empty(&c);
    expect(&c, err_of(&c)[0] == '\0', "nothing on stderr (--quiet)");
    expect(&c, file_size(tiny.out) > 0, "a non-empty %s", tiny.out);
    char xdmf[128];
    path_in(tiny.dir, "out.xdmf", xdmf, sizeof xdmf);
    expect(&c, file_size(xdmf) > 0, "a non-empty %s", xdmf);
    tiny.ok = !c.bad;
    finish(&c);
    cmd_free(&c);
  }
  if (!tiny.ok) {
    print_error("the tiny run (see the first failure) did not produce %s\n", tiny.out);
    fail();
  }
  return tiny.out;
}

/* A summary of `cellwork info FILE --json`, checked by Python's json module. */
typedef struct {
  char text[4096]; /* the lines printed by the script */
  int nstage;
  char stage[8][32], status[8][32], reason[8][256];
  int rows[8], last_inc[8];
  double last_rd[8];
} json_summary;

/* Prints, for each stage in the file: name, status, rows, last increment (or -1) and
 * last RD (or nan) separated by tabs, then the reason on its own line. */
static const char *const json_script =
    "import json, sys\n"
    "d = json.load(sys.stdin)\n"
    "assert isinstance(d, dict), 'not one JSON object'\n"
    "for name, s in d['stages'].items():\n"
    "    last = s['last']\n"
    "    print('%s\\t%s\\t%d\\t%d\\t%r' % (name, s['status'], s['rows'],\n"
    "          last['increment'] if last else -1, last['RD'] if last else float('nan')))\n"
    "    print(s['reason'].replace('\\n', ' '))\n";

/* Run info --json on file and the script on its output; fail the test when either fails. */
static void info_json(const char *file, json_summary *js)
{
  memset(js, 0, sizeof *js);
  cmd c;
  cmd_init(&c);
  cmd_args(&c, bin(), "info", file, "--json", (char *)NULL);
  c.timeout = 20;
  cmd_run(&c);
  expect_status(&c, CELL_EXIT_OK);
  expect(&c, out_of(&c)[0] == '{', "stdout starting with '{'");
  finish(&c);

  cmd p;
  cmd_init(&p);
  cmd_args(&p, PY, "-c", json_script, (char *)NULL);
  p.input = out_of(&c);
  p.timeout = 20;
  cmd_run(&p);
  expect_status(&p, 0);
  if (p.bad) {
    print_error("(the JSON checked is the stdout of: %s info %s --json)\n", bin(), file);
    print_stream("that stdout", out_of(&c));
  }
  cmd_free(&c);
  finish(&p);
  snprintf(js->text, sizeof js->text, "%s", out_of(&p));
  char *save = NULL;
  char *lines = strdup(out_of(&p));
  assert_non_null(lines);
  for (char *l = strtok_r(lines, "\n", &save); l && js->nstage < 8;
       l = strtok_r(NULL, "\n", &save)) {
    int k = js->nstage;
    char rd[64];
    if (sscanf(l, "%31[^\t]\t%31[^\t]\t%d\t%d\t%63s", js->stage[k], js->status[k], &js->rows[k],
               &js->last_inc[k], rd) != 5) {
      print_error("unexpected line from the JSON script: \"%s\"\n", l);
      free(lines);
      cmd_free(&p);
      fail();
    }
    js->last_rd[k] = strtod(rd, NULL);
    l = strtok_r(NULL, "\n", &save);
    snprintf(js->reason[k], sizeof js->reason[k], "%s", l ? l : "");
    js->nstage++;
  }
  free(lines);
  cmd_free(&p);
}

/* The summary of the tiny run's output (computed once). */
static const json_summary *tiny_json(void)
{
  static json_summary js;
  static int done;
  const char *out = tiny_run();
  if (!done) {
    info_json(out, &js);
    done = 1;
  }
  return &js;
}

static int js_find(const json_summary *js, const char *stage)
{
  for (int i = 0; i < js->nstage; i++)
    if (!strcmp(js->stage[i], stage)) return i;
  return -1;
}

/* ---- bad scenes -------------------------------------------------------------------------- */

/* `run FILE -o DIR/out.h5` on a bad scene: exit 2, exactly one line on stderr holding
 * "FILE" followed by the expected text (":LINE: [section] key: message"), "FILE:LINE:" in
 * any case, nothing on stdout, nothing written. */
static void test_bad_scene(void **state)
{
  tcase *t = *state;
  FILE *f = fopen(t->scene, "r");
  assert_non_null(f);
  char first[1024];
  if (!fgets(first, sizeof first, f)) first[0] = '\0';
  fclose(f);
  static const char tag[] = "# expect: ";
  if (strncmp(first, tag, strlen(tag)) != 0) {
    print_error("%s: the first line must be \"%s<part of the message>\"\n", t->scene, tag);
    fail();
  }
  char *want = first + strlen(tag);
  want[strcspn(want, "\r\n")] = '\0';

  cmd *c = &t->c; /* run by bad_setup */

  expect_status(c, CELL_EXIT_INPUT);
  expect_out_empty(c);
  expect_dir_empty(c, t->dir);
  const char *err = err_of(c);
  expect(c, count_lines(err) == 1 && err[strlen(err) - 1] == '\n',
         "exactly one line on stderr");
  /* the file, then ":LINE:" */
  char at[600];
  snprintf(at, sizeof at, "%s:", t->scene);
  const char *p = strstr(err, at);
  int has_line = 0;
  if (p) {
    p += strlen(at);
    const char *q = p;
    while (*q >= '0' && *q <= '9') q++;
    has_line = q > p && *q == ':';
  }
  expect(c, has_line, "stderr naming the file and a line: \"%s<LINE>:\"", at);
  /* the expected text right after the file name (it starts with ":LINE: [section] key:") */
  char full[1400];
  if (want[0] == ':') snprintf(full, sizeof full, "%s%s", t->scene, want);
  else snprintf(full, sizeof full, "%s", want);
  expect_err_has(c, full);
  finish(c);
}

static int by_name(const void *a, const void *b)
{
  return strcmp(((const tcase *)a)->scene, ((const tcase *)b)->scene);
}

/* The bad scenes (read from the directory now), sorted; *n their number. */
static tcase *bad_scenes(int *n)
{
  *n = 0;
  DIR *d = opendir(BAD_DIR);
  if (!d) return NULL;
  tcase *list = NULL;
  int cap = 0;
  struct dirent *e;
  while ((e = readdir(d))) {
    size_t len = strlen(e->d_name);
    if (len < 5 || strcmp(e->d_name + len - 4, ".ini") != 0) continue;
    if (*n == cap) {
      cap = cap ? 2 * cap : 64;
      tcase *l = realloc(list, (size_t)cap * sizeof *l);
      if (!l) break;
      list = l;
    }
    size_t sz = sizeof BAD_DIR + len + 1;
    char *path = malloc(sz);
    if (!path) break;
    snprintf(path, sz, "%s/%s", BAD_DIR, e->d_name);
    list[*n] = (tcase){.scene = path};
    (*n)++;
  }
  closedir(d);
  if (*n) qsort(list, (size_t)*n, sizeof *list, by_name);
  return list;
}

static tcase *bad_list;
static int bad_n;

/* The group's setup: `run SCENE -o DIR/out.h5` for every bad scene, each in its own
 * directory, several at a time. */
static int bad_setup(void **state)
{
  (void)state;
  cmd **cs = calloc((size_t)bad_n + 1, sizeof *cs);
  if (!cs) return -1;
  for (int i = 0; i < bad_n; i++) {
    tcase *t = &bad_list[i];
    snprintf(t->dir, sizeof t->dir, "/tmp/cellwork_cli_XXXXXX");
    if (!mkdtemp(t->dir)) {
      t->dir[0] = '\0';
      free(cs);
      return -1;
    }
    path_in(t->dir, "out.h5", t->out, sizeof t->out);
    cmd_init(&t->c);
    cmd_args(&t->c, bin(), "run", t->scene, "-o", t->out, (char *)NULL);
    t->c.timeout = 20;
    cs[i] = &t->c;
  }
  cmd_run_all(cs, bad_n);
  free(cs);
  return 0;
}

static int bad_teardown(void **state)
{
  tcase *t = *state;
  cmd_free(&t->c);
  rm_tree(t->dir);
  t->dir[0] = '\0';
  return 0;
}

static void test_bad_count(void **state)
{
  (void)state;
  int n;
  tcase *list = bad_scenes(&n);
  for (int i = 0; i < n; i++) free((char *)list[i].scene);
  free(list);
  if (n < 20) {
    print_error("expected at least 20 bad scenes in %s, found %d\n", BAD_DIR, n);
    fail();
  }
}

/* ---- bad arguments ------------------------------------------------------------------------ */

/* A batch of commands that must each exit 2, say a given text on stderr, print nothing on
 * stdout and write nothing.  Each command gets its own empty directory DIR/cK, and the
 * argument "@OUT" becomes DIR/cK/out.h5; the batch runs concurrently, then every failure
 * is printed and the test fails once. */
#define BATCH_MAX 32
typedef struct {
  const tcase *t;
  int n;
  cmd c[BATCH_MAX];
  const char *err_has[BATCH_MAX];
  char dir[BATCH_MAX][96];
  char *owned[BATCH_MAX][MAX_ARGS]; /* copies of the arguments */
} batch;

static batch *batch_new(const tcase *t)
{
  batch *b = calloc(1, sizeof *b);
  assert_non_null(b);
  b->t = t;
  return b;
}

/* Add one command: the arguments after bin(), up to a NULL. */
SENTINEL static void batch_add(batch *b, const char *err_has, ...)
{
  assert_true(b->n < BATCH_MAX);
  int k = b->n++;
  cmd *c = &b->c[k];
  cmd_init(c);
  c->timeout = 20;
  b->err_has[k] = err_has;
  snprintf(b->dir[k], sizeof b->dir[k], "%s/c%d", b->t->dir, k);
  assert_int_equal(mkdir(b->dir[k], 0700), 0);
  char out[128];
  path_in(b->dir[k], "out.h5", out, sizeof out);
  cmd_arg(c, bin());
  va_list ap;
  va_start(ap, err_has);
  const char *a;
  while ((a = va_arg(ap, const char *))) {
    char *copy = strdup(strcmp(a, "@OUT") ? a : out);
    assert_non_null(copy);
    b->owned[k][c->argc] = copy;
    cmd_arg(c, copy);
  }
  va_end(ap);
}

static void batch_free(batch *b)
{
  for (int k = 0; k < b->n; k++) {
    cmd_free(&b->c[k]);
    for (int j = 0; j < MAX_ARGS; j++) free(b->owned[k][j]);
  }
  free(b);
}

static void batch_check(batch *b)
{
  cmd *cs[BATCH_MAX];
  for (int k = 0; k < b->n; k++) cs[k] = &b->c[k];
  cmd_run_all(cs, b->n);
  int bad = 0;
  for (int k = 0; k < b->n; k++) {
    cmd *c = &b->c[k];
    expect_status(c, CELL_EXIT_INPUT);
    expect_out_empty(c);
    if (b->err_has[k]) expect_err_has(c, b->err_has[k]);
    expect_dir_empty(c, b->dir[k]);
    if (c->bad) {
      describe_outcome(c);
      bad = 1;
    }
  }
  batch_free(b);
  if (bad) fail();
}

static void test_bad_overrides(void **state)
{
  tcase *t = *state;
  batch *b = batch_new(t);
  batch_add(b, "--set:1: [geometry] radious: unknown key; did you mean 'radius'?",
            "run", MINIMAL, "-o", "@OUT", "--set", "geometry.radious=2", NULL);
  batch_add(b, "--set:2: [material] E: '1e' is not a number", "run", MINIMAL, "-o",
            "@OUT", "--set", "geometry.hoop_elements=12", "--set", "material.E=1e",
            NULL);
  batch_add(b, "--set:1: [material] nu: 0.7 is out of range: must be in (-1, 0.5)",
            "run", MINIMAL, "-o", "@OUT", "--set=material.nu=0.7", NULL);
  batch_add(b, "--set:1: [geometry] hoop_elements: 3 is out of range", "run",
            MINIMAL, "-o", "@OUT", "--set", "geometry.hoop_elements=3", NULL);
  batch_add(b, "--set:1: [geometry] hoop_elements: '9999999999' is out of the range",
            "run", MINIMAL, "-o", "@OUT", "--set", "geometry.hoop_elements=9999999999",
            NULL);
  batch_add(b, "--set:1: ", "run", MINIMAL, "-o", "@OUT", "--set", "radius=1", NULL);
  batch_add(b, "--set:1: [compaction] rd: ", "run", MINIMAL, "-o", "@OUT", "--set",
            "compaction.rd=0.5", NULL);
  /* a stage the scene cannot run: found before anything is written */
  batch_add(b, "stage 'ejection' drives the side plane", "run", MINIMAL, "-o",
            "@OUT", "--set", "compaction.side=none", NULL);
  /* mesh takes the same overrides */
  batch_add(b, "--set:1: [geometry] hoop_elements: 3 is out of range", "mesh",
            MINIMAL, "-o", "@OUT", "--set", "geometry.hoop_elements=3", NULL);
  batch_check(b);
}

static void test_bad_arguments(void **state)
{
  tcase *t = *state;
  batch *b = batch_new(t);
  batch_add(b, SCENES "/no-such-scene.ini: cannot open scene file", "run",
            SCENES "/no-such-scene.ini", "-o", "@OUT", NULL);
  batch_add(b, "no output file given (-o)", "run", MINIMAL, NULL);
  batch_add(b, "no output file given (-o)", "mesh", MINIMAL, NULL);
  batch_add(b, "unknown option '-o'", "run", MINIMAL, "-o", NULL);
  batch_add(b, "no scene file given", "run", "-o", "@OUT", NULL);
  batch_add(b, "unknown option '--bogus'", "run", MINIMAL, "-o", "@OUT", "--bogus",
            NULL);
  batch_add(b, "unexpected argument 'extra'", "run", MINIMAL, "-o", "@OUT", "extra",
            NULL);
  batch_add(b, "unknown command 'bogus'", "bogus", MINIMAL, "-o", "@OUT", NULL);
  batch_add(b, "usage:", NULL);
  batch_add(b, "usage:", "info", NULL);
  batch_add(b, "no such file", "info", "@OUT", NULL);
  batch_add(b, "not an HDF5 file", "info", MINIMAL, NULL);
  batch_check(b);
}

/* --from errors: the spec, the file, the stage.  The source is the tiny run's output. */
static void test_bad_from(void **state)
{
  tcase *t = *state;
  const char *src = tiny_run();
  batch *b = batch_new(t);
  char spec[256], missing[160];
  path_in(t->dir, "missing.h5", missing, sizeof missing);
  const char *bad_specs[] = {src, "", ":compaction", NULL};
  for (int i = 0; bad_specs[i]; i++)
    batch_add(b, "expected FILE.h5:STAGE", "run", MINIMAL, "-o", "@OUT", TINY_SETS,
              "--from", bad_specs[i], NULL);
  snprintf(spec, sizeof spec, "%s:", src);
  batch_add(b, "expected FILE.h5:STAGE", "run", MINIMAL, "-o", "@OUT", TINY_SETS,
            "--from", spec, NULL);
  /* a missing file */
  snprintf(spec, sizeof spec, "%s:compaction", missing);
  batch_add(b, "no such file", "run", MINIMAL, "-o", "@OUT", TINY_SETS, "--from",
            spec, NULL);
  /* not an output file */
  batch_add(b, "not an HDF5 file", "run", MINIMAL, "-o", "@OUT", TINY_SETS, "--from",
            MINIMAL ":compaction", NULL);
  /* stages the file lacks (the message lists the stages it has) */
  snprintf(spec, sizeof spec, "%s:unloading", src);
  batch_add(b, "no stage \"unloading\" (stages in the file: compaction)", "run",
            MINIMAL, "-o", "@OUT", TINY_SETS, "--from", spec, NULL);
  snprintf(spec, sizeof spec, "%s:ejection", src);
  batch_add(b, "no stage \"ejection\"", "run", MINIMAL, "-o", "@OUT", TINY_SETS,
            "--from", spec, NULL);
  /* a name that is no stage, and a probe */
  snprintf(spec, sizeof spec, "%s:bogus", src);
  batch_add(b, "unknown stage 'bogus'", "run", MINIMAL, "-o", "@OUT", TINY_SETS,
            "--from", spec, NULL);
  snprintf(spec, sizeof spec, "%s:probe-normal", src);
  batch_add(b, "a probe's end starts nothing", "run", MINIMAL, "-o", "@OUT",
            TINY_SETS, "--from", spec, NULL);
  /* another mesh than the source's */
  snprintf(spec, sizeof spec, "%s:compaction", src);
  batch_add(b, "a restart needs the same mesh", "run", MINIMAL, "-o", "@OUT", "--set",
            "geometry.hoop_elements=16", "--from", spec, NULL);
  batch_check(b);
}

/* A "scene" without end: /dev/zero (a NUL at once), a stream of 10 kB without a line
 * end on stdin (the line limit): exit 2 at once, one line naming the file and line 1,
 * nothing written.  The line buffer had no limit: `run /dev/zero` grew by 200 MB/s until
 * the deadline killed it. */
static void test_endless_scene(void **state)
{
  tcase *t = *state;
  size_t n = 10000;
  char *stream = malloc(n + 1);
  assert_non_null(stream);
  memset(stream, 'a', n);
  stream[n] = '\0';
  batch *b = batch_new(t);
  batch_add(b, "/dev/zero:1: line contains a NUL byte", "run", "/dev/zero", "-o", "@OUT",
            NULL);
  batch_add(b, "/dev/stdin:1: line too long: more than 4096 characters", "run", "/dev/stdin",
            "-o", "@OUT", NULL);
  b->c[1].input = stream;
  for (int k = 0; k < b->n; k++) b->c[k].timeout = 10;
  batch_check(b);
  free(stream);
}

/* ---- mesh -------------------------------------------------------------------------------- */

static void test_mesh(void **state)
{
  tcase *t = *state;
  char msh[128];
  path_in(t->dir, "cell.msh", msh, sizeof msh);
  cmd c;
  cmd_init(&c);
  cmd_args(&c, bin(), "mesh", MINIMAL, "-o", msh, "--set", "geometry.hoop_elements=8",
           (char *)NULL);
  c.timeout = 20;
  cmd_run(&c);
  expect_status(&c, CELL_EXIT_OK);
  expect_out_empty(&c);
  size_t n = 0;
  char *text = read_all(msh, &n);
  expect(&c, text && n > 0, "a non-empty %s", msh);
  if (text) {
    expect(&c, !strncmp(text, "$MeshFormat\n", 12), "%s starting with \"$MeshFormat\\n\", not "
           "\"%.20s\"", msh, text);
    expect(&c, n > 12 && !strncmp(text + 12, "4.1 ", 4), "version 4.1 on the line after "
           "$MeshFormat, not \"%.20s\"", n > 12 ? text + 12 : "");
    expect(&c, strstr(text, "$Nodes\n") && strstr(text, "$Elements\n"),
           "$Nodes and $Elements sections in %s", msh);
  }
  free(text);
  finish(&c);
  cmd_free(&c);
}

/* ---- the tiny run and its read-back --------------------------------------------------- */

static void test_run_tiny(void **state)
{
  (void)state;
  tiny_run();
}

static void test_info_json(void **state)
{
  (void)state;
  json_summary js;
  info_json(tiny_run(), &js);
  int k = js_find(&js, "compaction");
  int ok = js.nstage == 1 && k == 0 && !strcmp(js.status[k], "converged") &&
           fabs(js.last_rd[k] - TINY_RD) <= RD_TOL && js.rows[k] >= 2;
  if (!ok) {
    print_error("info %s --json: expected one stage, compaction, converged, with last RD "
                "within 1e-6 of %.2f and at least 2 rows; got:\n%s",
                tiny.out, TINY_RD, js.text);
    fail();
  }
  /* the human summary too */
  cmd c;
  cmd_init(&c);
  cmd_args(&c, bin(), "info", tiny.out, (char *)NULL);
  cmd_run(&c);
  expect_status(&c, CELL_EXIT_OK);
  expect(&c, strstr(out_of(&c), "compaction") && strstr(out_of(&c), "converged"),
         "stdout naming the stage compaction, converged");
  finish(&c);
  cmd_free(&c);
}

/* Split one CSV line into fields (in place); returns their number. */
static int split_csv(char *line, char **field, int max)
{
  int n = 0;
  char *save = NULL;
  for (char *f = strtok_r(line, ",", &save); f && n < max; f = strtok_r(NULL, ",", &save))
    field[n++] = f;
  return n;
}

static int is_number(const char *s)
{
  char *end;
  if (!*s) return 0;
  double v = strtod(s, &end);
  return *end == '\0' && isfinite(v);
}

static void test_history_csv(void **state)
{
  (void)state;
  const json_summary js = *tiny_json();
  int k = js_find(&js, "compaction");
  assert_true(k >= 0);
  cmd c;
  cmd_init(&c);
  cmd_args(&c, bin(), "history", tiny.out, "compaction", "--csv", (char *)NULL);
  cmd_run(&c);
  expect_status(&c, CELL_EXIT_OK);
  expect(&c, err_of(&c)[0] == '\0', "nothing on stderr");
  char *text = strdup(out_of(&c));
  assert_non_null(text);
  char *save = NULL;
  char *header = strtok_r(text, "\n", &save);
  static const char *const need[] = {"increment", "time", "Lx", "Ly", "RD", "Fx",
                            "Fy", "a_top", "a_side"};
  char *col[64];
  int ncol = header ? split_csv(header, col, 64) : 0;
  for (size_t i = 0; i < sizeof need / sizeof *need; i++) {
    int found = 0;
    for (int j = 0; j < ncol; j++) found |= !strcmp(col[j], need[i]);
    expect(&c, found, "a header column \"%s\"", need[i]);
  }
  int rows = 0, bad_row = 0, last_inc = -1;
  double last_rd = NAN;
  int irc = -1, ird = -1;
  for (int j = 0; j < ncol; j++) {
    if (!strcmp(col[j], "increment")) irc = j;
    if (!strcmp(col[j], "RD")) ird = j;
  }
  for (char *l = strtok_r(NULL, "\n", &save); l; l = strtok_r(NULL, "\n", &save)) {
    char *f[64];
    int nf = split_csv(l, f, 64);
    int numeric = nf == ncol;
    for (int j = 0; j < nf; j++) numeric &= is_number(f[j]);
    if (!numeric && !bad_row) bad_row = rows + 1;
    if (numeric && irc >= 0) last_inc = atoi(f[irc]);
    if (numeric && ird >= 0) last_rd = strtod(f[ird], NULL);
    rows++;
  }
  free(text);
  expect(&c, rows == js.rows[k], "%d data rows (the JSON's rows), got %d", js.rows[k], rows);
  expect(&c, !bad_row, "every data row %d numbers (row %d is not)", ncol, bad_row);
  expect(&c, last_inc == js.last_inc[k], "the last row at increment %d (the JSON's), got %d",
         js.last_inc[k], last_inc);
  expect(&c, last_rd == js.last_rd[k], "the last RD %.17g (the JSON's), got %.17g",
         js.last_rd[k], last_rd);
  finish(&c);
  cmd_free(&c);
}

/* profile at an increment, one plane: header, then rows of two numbers; *nrow their
 * number. */
static void check_profile(const char *file, const char *inc, const char *plane,
                 const char *header, int *nrow)
{
  cmd c;
  cmd_init(&c);
  cmd_args(&c, bin(), "profile", file, "compaction", inc, "--plane", plane, "--csv",
           (char *)NULL);
  cmd_run(&c);
  expect_status(&c, CELL_EXIT_OK);
  expect(&c, err_of(&c)[0] == '\0', "nothing on stderr");
  char *text = strdup(out_of(&c));
  assert_non_null(text);
  char *save = NULL;
  char *h = strtok_r(text, "\n", &save);
  expect(&c, h && !strcmp(h, header), "the header \"%s\"", header);
  int rows = 0, bad_row = 0;
  double prev = -INFINITY;
  int sorted = 1;
  for (char *l = strtok_r(NULL, "\n", &save); l; l = strtok_r(NULL, "\n", &save)) {
    char *f[4];
    int nf = split_csv(l, f, 4);
    rows++;
    if (nf != 2 || !is_number(f[0]) || !is_number(f[1])) {
      if (!bad_row) bad_row = rows;
      continue;
    }
    double x = strtod(f[0], NULL);
    if (x < prev) sorted = 0;
    prev = x;
  }
  free(text);
  expect(&c, !bad_row, "rows of two numbers (row %d is not)", bad_row);
  expect(&c, sorted, "rows sorted by coordinate");
  *nrow = rows;
  finish(&c);
  cmd_free(&c);
}

static void test_profile_csv(void **state)
{
  (void)state;
  const json_summary js = *tiny_json();
  int k = js_find(&js, "compaction");
  assert_true(k >= 0);
  char inc[32];
  snprintf(inc, sizeof inc, "%d", js.last_inc[k]);
  int ntop, nside, n0;
  check_profile(tiny.out, inc, "top", "x,p", &ntop);
  check_profile(tiny.out, inc, "side", "y,p", &nside);
  check_profile(tiny.out, "0", "top", "x,p", &n0);
  if (ntop < 1 || nside < 1 || n0 != 0) {
    print_error("profile: expected contact on both planes at increment %s (got %d top and %d "
                "side rows) and none at increment 0 (got %d rows)\n", inc, ntop, nside, n0);
    fail();
  }
}

/* A stage or an increment that is not in the file: exit 2, a message, nothing on stdout. */
static void test_missing_stage_increment(void **state)
{
  tcase *t = *state;
  const json_summary js = *tiny_json();
  int k = js_find(&js, "compaction");
  assert_true(k >= 0);
  batch *b = batch_new(t);
  char next[32], last[32];
  snprintf(next, sizeof next, "%d", js.last_inc[k] + 1);
  snprintf(last, sizeof last, "%d", js.last_inc[k]);
  batch_add(b, "no stage \"ejection\" (stages in the file: compaction)", "history",
            tiny.out, "ejection", "--csv", NULL);
  batch_add(b, "no stage \"bogus\"", "history", tiny.out, "bogus", "--csv", NULL);
  batch_add(b, "no stage \"unloading\"", "profile", tiny.out, "unloading", last,
            "--plane", "top", "--csv", NULL);
  batch_add(b, "has no increment", "profile", tiny.out, "compaction", next, "--plane",
            "top", "--csv", NULL);
  batch_add(b, "-1", "profile", tiny.out, "compaction", "-1", "--plane",
            "side", "--csv", NULL);
  batch_add(b, "INCREMENT must be an integer", "profile", tiny.out, "compaction",
            "1x", "--plane", "top", "--csv", NULL);
  batch_add(b, "--plane top|side is required", "profile", tiny.out, "compaction",
            last, "--csv", NULL);
  batch_add(b, "--plane top|side is required", "profile", tiny.out, "compaction",
            last, "--plane", "diagonal", "--csv", NULL);
  batch_check(b);
}

/* An increment beyond the range of int must not wrap around to an existing one:
 * 2^32 + K names no increment, even though (int)(2^32 + K) == K. */
static void test_profile_increment_overflow(void **state)
{
  tcase *t = *state;
  const json_summary js = *tiny_json();
  int k = js_find(&js, "compaction");
  assert_true(k >= 0);
  batch *b = batch_new(t);
  char big[32];
  snprintf(big, sizeof big, "%lld", 4294967296LL + js.last_inc[k]);
  batch_add(b, "INCREMENT", "profile", tiny.out, "compaction", big, "--plane", "top",
            "--csv", NULL);
  batch_check(b);
}

/* ---- restart --------------------------------------------------------------------------- */

static void test_from_restart(void **state)
{
  tcase *t = *state;
  const char *src = tiny_run();
  char out[128], spec[256];
  path_in(t->dir, "restart.h5", out, sizeof out);
  snprintf(spec, sizeof spec, "%s:compaction", src);
  cmd c;
  cmd_init(&c);
  cmd_args(&c, bin(), "run", MINIMAL, "-o", out, TINY_SETS, "--set",
           "run.stages=compaction unloading", "--from", spec, "--quiet", (char *)NULL);
  c.timeout = 30;
  cmd_run(&c);
  expect_status(&c, CELL_EXIT_OK);
  expect_out_empty(&c);
  finish(&c);
  cmd_free(&c);
  json_summary js, js0;
  info_json(out, &js);
  info_json(src, &js0);
  int k = js_find(&js, "compaction"), u = js_find(&js, "unloading");
  int ok = js.nstage == 2 && k == 0 && u == 1 && !strcmp(js.status[k], "converged") &&
           js.last_rd[k] == js0.last_rd[0] && js.rows[k] == js0.rows[0];
  if (!ok) {
    print_error("restart into %s: expected the source's compaction (rows %d, last RD %.17g) "
                "copied, then unloading; got:\n%s", out, js0.rows[0], js0.last_rd[0], js.text);
    fail();
  }
}

/* ---- a run that cannot go on: exit 3, a diagnosis, a valid file ---------------------- */

/* Every floating-point value in the file -- datasets, the fields of compound datasets,
 * attributes -- finite (the brief: never NaN in the output). */
static const char *const finite_script =
    "import sys, h5py, numpy as np\n"
    "bad = []\n"
    "def check(name, a):\n"
    "    a = np.asarray(a)\n"
    "    if a.dtype.names:\n"
    "        for n in a.dtype.names: check(name + '.' + n, a[n])\n"
    "    elif a.dtype.kind == 'f' and not np.isfinite(a).all(): bad.append(name)\n"
    "def walk(name, o):\n"
    "    for k, v in o.attrs.items(): check(name + '@' + k, v)\n"
    "    if isinstance(o, h5py.Dataset): check(name, o[()])\n"
    "with h5py.File(sys.argv[1], 'r') as f:\n"
    "    for k, v in f.attrs.items(): check('/@' + k, v)\n"
    "    f.visititems(walk)\n"
    "assert not bad, 'not finite: ' + ', '.join(bad[:5])\n";

static void expect_finite_file(const char *file)
{
  cmd p;
  cmd_init(&p);
  cmd_args(&p, PY, "-c", finite_script, file, (char *)NULL);
  p.timeout = 30;
  cmd_run(&p);
  expect_status(&p, 0);
  finish(&p);
  cmd_free(&p);
}

/* Newton allowed two iterations and the step two halvings cannot converge: the first
 * stage stops at once (exit 3) with its diagnosis on stderr (the minimum step, and why
 * Newton failed there: the iteration limit), and the file is complete, holding the
 * initial state (increment 0) as the last converged one.  The tolerance is the one the
 * scene was found with (1e-8, the default until session 17; with 1e-5 fourteen increments
 * converge in two iterations before the stop), as in the golden case "stuck".  A restart
 * whose second stage hits the increment guard keeps the copied compaction and the two
 * converged unloading increments. */
static void test_no_convergence(void **state)
{
  tcase *t = *state;
  char out[128];
  path_in(t->dir, "stuck.h5", out, sizeof out);
  cmd c;
  cmd_init(&c);
  cmd_args(&c, bin(), "run", MINIMAL, "-o", out, TINY_SETS, "--set",
           "run.stages=compaction unloading", "--set", "solver.max_iterations=2", "--set",
           "solver.target_iterations=1", "--set", "solver.min_step=0.25", "--set",
           "solver.tol_force=1e-8", (char *)NULL);
  c.timeout = 30;
  cmd_run(&c);
  expect_status(&c, CELL_EXIT_STOPPED);
  expect_err_has(&c, "compaction: stopped (no convergence at the minimum step");
  expect_err_has(&c, "Newton at its iteration limit (2)");
  expect_out_empty(&c);
  finish(&c);
  cmd_free(&c);
  json_summary js;
  info_json(out, &js);
  if (!(js.nstage == 1 && !strcmp(js.stage[0], "compaction") &&
        !strcmp(js.status[0], "stopped") && strstr(js.reason[0], "iteration limit (2)") &&
        js.rows[0] == 1 && js.last_inc[0] == 0)) {
    print_error("%s: expected only compaction, stopped for no convergence, holding "
                "increment 0; got:\n%s", out, js.text);
    fail();
  }
  expect_finite_file(out);

  const char *src = tiny_run();
  char spec[256];
  snprintf(spec, sizeof spec, "%s:compaction", src);
  path_in(t->dir, "guard.h5", out, sizeof out);
  cmd_init(&c);
  cmd_args(&c, bin(), "run", MINIMAL, "-o", out, TINY_SETS, "--set",
           "run.stages=compaction unloading ejection", "--set", "solver.max_increments=2",
           "--from", spec, "--quiet", (char *)NULL);
  c.timeout = 30;
  cmd_run(&c);
  expect_status(&c, CELL_EXIT_STOPPED);
  finish(&c);
  cmd_free(&c);
  json_summary js0;
  info_json(out, &js);
  info_json(src, &js0);
  int k = js_find(&js, "compaction"), u = js_find(&js, "unloading");
  if (!(js.nstage == 2 && k == 0 && u == 1 && !strcmp(js.status[k], "converged") &&
        js.rows[k] == js0.rows[0] && js.last_rd[k] == js0.last_rd[0] &&
        !strcmp(js.status[u], "stopped") && strstr(js.reason[u], "maximum number of increments") &&
        js.rows[u] == 3 && js.last_inc[u] == 2)) {
    print_error("%s: expected the source's compaction, then unloading stopped by the "
                "increment guard after increment 2 (no ejection); got:\n%s", out, js.text);
    fail();
  }
  expect_finite_file(out);
}

/* The output is the source under another name (DIR/./src.h5 and DIR/src.h5): the run must
 * refuse it, as it refuses the same spelling, and leave the source as it was. */
static void test_from_same_file_other_name(void **state)
{
  tcase *t = *state;
  const char *src0 = tiny_run();
  char src[128], alias[160], spec[200];
  path_in(t->dir, "src.h5", src, sizeof src);
  snprintf(alias, sizeof alias, "%s/./src.h5", t->dir);
  copy_file(src0, src);
  size_t n0, n1;
  char *before = read_all(src, &n0);
  assert_non_null(before);

  /* the same spelling: refused */
  snprintf(spec, sizeof spec, "%s:compaction", src);
  cmd a;
  cmd_init(&a);
  cmd_args(&a, bin(), "run", MINIMAL, "-o", src, TINY_SETS, "--set",
           "run.stages=compaction unloading", "--from", spec, "--quiet", (char *)NULL);
  cmd_run(&a);
  expect_status(&a, CELL_EXIT_INPUT);
  expect_err_has(&a, "the output must be another file");
  finish(&a);
  cmd_free(&a);

  /* another spelling of the same file */
  snprintf(spec, sizeof spec, "%s:compaction", alias);
  cmd c;
  cmd_init(&c);
  cmd_args(&c, bin(), "run", MINIMAL, "-o", src, TINY_SETS, "--set",
           "run.stages=compaction unloading", "--from", spec, "--quiet", (char *)NULL);
  cmd_run(&c);
  expect_status(&c, CELL_EXIT_INPUT);
  expect_err_has(&c, "the output must be another file");
  char *after = read_all(src, &n1);
  expect(&c, after && n1 == n0 && !memcmp(before, after, n0),
         "the source %s unchanged (it was %zu bytes, it is %zu bytes%s)", src, n0,
         after ? n1 : 0, after && n1 == n0 ? ", different content" : "");
  free(before);
  free(after);
  if (c.bad) {
    /* show what became of the source */
    cmd i;
    cmd_init(&i);
    cmd_args(&i, bin(), "info", src, (char *)NULL);
    cmd_run(&i);
    print_error("info of the source afterwards:\n%s", out_of(&i));
    cmd_free(&i);
  }
  finish(&c);
  cmd_free(&c);
}

/* ---- hostile paths, one writer, readers, bad sources (issue 13) --------------------------- */

/* The entries of dir must be exactly `want` (space separated, sorted as listed). */
static void expect_dir_is(cmd *c, const char *dir, const char *want)
{
  char names[1024];
  dir_list(dir, names, sizeof names);
  /* compare as sets: dir_list gives readdir's order */
  char a[1040], b[1024];
  snprintf(a, sizeof a, " %s ", names);
  snprintf(b, sizeof b, "%s", want);
  int ok = 1, na = 0, nb = 0;
  for (char *w = strtok(b, " "); w; w = strtok(NULL, " ")) {
    char k[300];
    snprintf(k, sizeof k, " %s ", w);
    ok &= strstr(a, k) != NULL;
    nb++;
  }
  for (const char *q = names; *q;) {
    while (*q == ' ') q++;
    if (!*q) break;
    na++;
    while (*q && *q != ' ') q++;
  }
  expect(c, ok && na == nb, "exactly \"%s\" in %s, found: \"%s\"", want, dir, names);
}

/* Every output path a user can hand `run` that it must not write: refused before any
 * work with exit 2 and a message, nothing written, nothing read changed.  Before issue 13:
 * /dev/null crashed (exit 139) after the run, -o SCENE overwrote the scene with HDF5 and
 * exited 0, the others failed after meshing with exit 1, a directory x.xdmf left x.h5. */
static void test_out_paths(void **state)
{
  tcase *t = *state;
  char scene[160], link[160], sub[160], missing[200], longp[600], xdir[160], xout[160];
  path_in(t->dir, "s.ini", scene, sizeof scene);
  path_in(t->dir, "link.h5", link, sizeof link);
  path_in(t->dir, "sub", sub, sizeof sub);
  path_in(t->dir, "x.xdmf", xdir, sizeof xdir);
  path_in(t->dir, "x.h5", xout, sizeof xout);
  snprintf(missing, sizeof missing, "%s/no/such/dir/out.h5", t->dir);
  char name[300];
  memset(name, 'a', 290);
  strcpy(name + 290, ".h5");
  snprintf(longp, sizeof longp, "%s/%s", t->dir, name);
  copy_file(MINIMAL, scene);
  assert_int_equal(symlink(scene, link), 0);
  char lk[170], lkout[170];
  path_in(t->dir, "y.h5.lock", lk, sizeof lk);
  path_in(t->dir, "y.h5", lkout, sizeof lkout);
  char notes[170];
  path_in(t->dir, "notes.txt", notes, sizeof notes);
  copy_file(MINIMAL, notes);
  assert_int_equal(symlink(notes, lk), 0); /* the lock would truncate what it points to */
  assert_int_equal(mkdir(sub, 0755), 0);
  assert_int_equal(mkdir(xdir, 0755), 0);
  size_t n0;
  char *before = read_all(scene, &n0);
  assert_non_null(before);
  struct {
    const char *out, *msg;
  } cases[] = {
      {"/dev/null", "not a regular file"}, {"/dev/full", "not a regular file"},
      {missing, "No such file or directory"}, {sub, "a directory"},
      {"", "empty path"},                    {longp, "too long"},
      {scene, "the scene this run reads"},   {link, "the scene this run reads"},
      {xout, "XDMF companion"},              {lkout, "a symbolic link"},
  };
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    cmd c;
    cmd_init(&c);
    cmd_args(&c, bin(), "run", scene, "-o", cases[i].out, TINY_SETS, "--set",
             "run.stages=compaction", "--quiet", (char *)NULL);
    cmd_run(&c);
    expect_status(&c, CELL_EXIT_INPUT);
    expect_err_has(&c, cases[i].msg);
    expect_out_empty(&c);
    expect_dir_is(&c, t->dir, "s.ini link.h5 notes.txt y.h5.lock sub x.xdmf");
    size_t n1;
    char *after = read_all(scene, &n1);
    expect(&c, after && n1 == n0 && !memcmp(before, after, n0), "the scene %s unchanged", scene);
    free(after);
    finish(&c);
    cmd_free(&c);
  }
  free(before);
}

/* One writer per output: a second run on the output of a running one is refused (exit 2,
 * naming the reason) and changes nothing; the first completes.  Before issue 13 both
 * exited 0 and the file could mix the two runs. */
static void test_one_writer(void **state)
{
  tcase *t = *state;
  char out[160];
  path_in(t->dir, "w.h5", out, sizeof out);
  cmd a, b;
  cmd_init(&a);
  cmd_init(&b);
  /* a few seconds (N = 60 to RD 0.90 and back); the second starts 0.5 s later */
  cmd_args(&a, bin(), "run", "studies/default.ini", "-o", out, "--set",
           "geometry.hoop_elements=60", "--set", "run.stages=compaction unloading", "--set",
           "compaction.rd=0.90", "--quiet", (char *)NULL);
  cmd_args(&b, bin(), "run", MINIMAL, "-o", out, TINY_SETS, "--set", "run.stages=compaction",
           "--quiet", (char *)NULL);
  a.timeout = 60;
  b.start_after = 0.5;
  cmd *both[2] = {&a, &b};
  cmd_run_all(both, 2);
  expect(&b, a.seconds > b.start_after + b.seconds,
         "the first run (%.1f s) still running when the second ended", a.seconds);
  expect_status(&b, CELL_EXIT_INPUT);
  expect_err_has(&b, "is being written by another run");
  expect_status(&a, CELL_EXIT_OK);
  expect_dir_is(&a, t->dir, "w.h5 w.xdmf");
  finish(&b);
  json_summary js;
  info_json(out, &js);
  expect(&a, js.nstage == 2 && js_find(&js, "unloading") == 1 &&
                 fabs(js.last_rd[0] - 0.90) <= RD_TOL,
         "the file holding the first run's two stages; info --json gave:\n%s", js.text);
  finish(&a);
  cmd_free(&a);
  cmd_free(&b);
}

typedef struct {
  const char *path;
  hid_t f;
} held_file;

static void hold_open(void *ctx)
{
  held_file *h = ctx;
  h->f = H5Fopen(h->path, H5F_ACC_RDONLY, H5P_DEFAULT); /* HDF5's own locking, as h5py */
}

/* A reader holding the output open (read-only, HDF5's default file locking, as h5py or
 * ParaView do) from the first stage on: the writer completes every stage, and the reader
 * keeps a consistent file.  Before issue 13 the next stage's write failed ("could not
 * open the file for writing"): exit 1, the converged stage lost. */
static void test_reader_holds(void **state)
{
  tcase *t = *state;
  char out[160];
  path_in(t->dir, "r.h5", out, sizeof out);
  held_file h = {out, -1};
  cmd c;
  cmd_init(&c);
  /* (minimal.ini's axisymmetric cell at N = 12 does not eject: the plane-strain one) */
  cmd_args(&c, bin(), "run", "studies/default.ini", "-o", out, "--set",
           "geometry.hoop_elements=24", "--set", "compaction.rd=0.80", "--set",
           "run.stages=compaction unloading ejection", (char *)NULL);
  c.trigger = "cellwork: compaction: ";
  c.on_trigger = hold_open;
  c.trigger_ctx = &h;
  c.after_trigger = 60;
  cmd_run(&c);
  expect(&c, c.triggered && h.f >= 0, "the output opened by the reader after the first stage");
  expect_status(&c, CELL_EXIT_OK);
  json_summary js;
  info_json(out, &js);
  expect(&c, js.nstage == 3, "three stages in the file; info --json gave:\n%s", js.text);
  if (h.f >= 0) {
    /* the reader's version: still a whole file, with at least the first stage */
    H5G_info_t gi;
    hid_t g = H5Gopen2(h.f, "/stages", H5P_DEFAULT);
    expect(&c, g >= 0 && H5Gget_info(g, &gi) >= 0 && gi.nlinks >= 1,
           "the held file still readable, with its stages");
    if (g >= 0) H5Gclose(g);
    H5Fclose(h.f);
  }
  expect_dir_is(&c, t->dir, "r.h5 r.xdmf");
  finish(&c);
  cmd_free(&c);
}

/* Put NaN at element `at` of dataset `name` (a double array, or the member `member` of a
 * compound) in file `path`. */
static void poison(const char *path, const char *name, const char *member, size_t at)
{
  hid_t f = H5Fopen(path, H5F_ACC_RDWR, H5P_DEFAULT);
  assert_true(f >= 0);
  hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
  assert_true(d >= 0);
  hid_t ft = H5Dget_type(d), sp = H5Dget_space(d);
  size_t size = H5Tget_size(ft), off = 0;
  hssize_t n = H5Sget_simple_extent_npoints(sp);
  assert_true(n > (hssize_t)at);
  if (member) {
    int k = H5Tget_member_index(ft, member);
    assert_true(k >= 0);
    off = H5Tget_member_offset(ft, (unsigned)k);
  }
  unsigned char *buf = malloc((size_t)n * size);
  assert_non_null(buf);
  assert_true(H5Dread(d, ft, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) >= 0);
  double nan = NAN;
  memcpy(buf + (member ? at * size + off : at * sizeof(double)), &nan, sizeof nan);
  assert_true(H5Dwrite(d, ft, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) >= 0);
  free(buf);
  H5Sclose(sp);
  H5Tclose(ft);
  H5Dclose(d);
  H5Fclose(f);
}

/* A restart from a source holding NaN (its checkpoint, its history) is refused before
 * anything is written.  Before issue 13 the checkpoint's NaN ran (exit 0) and the
 * history's was copied into the new file (exit 1, the file left behind). */
static void test_from_bad_values(void **state)
{
  tcase *t = *state;
  const char *src0 = tiny_run();
  static const char *const where[][2] = {
      {"/stages/compaction/checkpoint/u", NULL},
      {"/stages/compaction/checkpoint/sig", NULL},
      {"/stages/compaction/history", "Fy"},
  };
  for (size_t i = 0; i < sizeof where / sizeof where[0]; i++) {
    char src[160], out[160], spec[200];
    path_in(t->dir, "src.h5", src, sizeof src);
    path_in(t->dir, "out.h5", out, sizeof out);
    copy_file(src0, src);
    poison(src, where[i][0], where[i][1], 1);
    snprintf(spec, sizeof spec, "%s:compaction", src);
    cmd c;
    cmd_init(&c);
    cmd_args(&c, bin(), "run", MINIMAL, "-o", out, TINY_SETS, "--set",
             "run.stages=compaction unloading", "--from", spec, "--quiet", (char *)NULL);
    cmd_run(&c);
    expect_status(&c, CELL_EXIT_INPUT);
    expect_err_has(&c, "NaN");
    expect_dir_is(&c, t->dir, "src.h5");
    if (c.bad) print_error("the NaN was put into %s (%s)\n", where[i][0], where[i][1] ? where[i][1] : "");
    finish(&c);
    cmd_free(&c);
  }
}

/* A signal while gmsh meshes (nothing polls there): exit 130 within a second, nothing
 * written.  Before issue 13 signals were blocked from before parsing, and a run that hung
 * in the mesher (radius 1e20) or in the parser (/dev/zero) could not be stopped. */
static void test_signal_in_setup(void **state)
{
  tcase *t = *state;
  char out[160];
  path_in(t->dir, "m.h5", out, sizeof out);
  cmd c;
  cmd_init(&c);
  /* meshing N = 1080 takes seconds */
  cmd_args(&c, bin(), "run", "studies/default.ini", "-o", out, "--set",
           "geometry.hoop_elements=1080", "--set", "run.stages=compaction", "--quiet",
           (char *)NULL);
  /* the watcher ends the run 0.7 s after the signal (measured 0.73 s); the check allows
   * a loaded machine's scheduling on top, and still fails a run that does not stop */
  c.signal_at = 0.5;
  c.trigger_sig = SIGTERM;
  c.after_trigger = 3.0;
  cmd_run(&c);
  expect(&c, c.triggered, "SIGTERM sent");
  expect_status(&c, CELL_EXIT_SIGNAL);
  expect(&c, c.seconds - c.trigger_at <= 1.5, "the exit within 1.5 s of SIGTERM (took %.2f s)",
         c.seconds - c.trigger_at);
  expect_dir_empty(&c, t->dir);
  finish(&c);
  cmd_free(&c);
}

/* ---- resumable runs (issue 13, defect 9) -------------------------------------------------- */

/* The whole life of the default cell at N = 24 (about 2 s alone), and with a checkpoint at
 * every clean point (run.checkpoint_every = 0: every moment a kill can come has one
 * close before it). */
#define LIFE24 "studies/default.ini", "--set", "geometry.hoop_elements=24"

/* Every stage of two files equal, history (but the wall time) and results to the bit. */
/* The /results of a and b named in names[n]: finite in a and the same bits in b. */
static void expect_same_results(cmd *c, const char *a, const char *b,
                                const char *const *names, size_t n)
{
  for (size_t k = 0; k < n; k++) {
    double v[2] = {NAN, NAN};
    const char *f[2] = {a, b};
    for (int j = 0; j < 2; j++) {
      hid_t h = H5Fopen(f[j], H5F_ACC_RDONLY, H5P_DEFAULT);
      hid_t at = h >= 0 ? H5Aopen_by_name(h, "results", names[k], H5P_DEFAULT, H5P_DEFAULT) : -1;
      if (at >= 0) H5Aread(at, H5T_NATIVE_DOUBLE, &v[j]);
      if (at >= 0) H5Aclose(at);
      if (h >= 0) H5Fclose(h);
    }
    expect(c, isfinite(v[0]) && !memcmp(&v[0], &v[1], sizeof(double)),
           "/results %s: %.17g uninterrupted, %.17g resumed", names[k], v[0], v[1]);
  }
}

/* Every stage's history of a and b the same (but the wall column), bit for bit. */
static void expect_same_stages(cmd *c, const char *a, const char *b)
{
  for (int i = 0; i < CELL_STAGE_COUNT; i++) {
    const char *st = cell_stage_name((cell_stage_id)i);
    cell_stage_record ra, rb;
    int ea = cell_output_read_stage(a, st, &ra), eb = cell_output_read_stage(b, st, &rb);
    expect(c, ea == eb && ea >= 0, "%s: read %d from %s, %d from %s", st, ea, a, eb, b);
    if (ea == 0 && eb == 0) {
      int same = ra.nrow == rb.nrow && ra.status == rb.status && !strcmp(ra.reason, rb.reason);
      for (int k = 0; same && k < ra.nrow * CELL_H_NCOL; k++)
        same = k % CELL_H_NCOL == CELL_H_WALL ||
               !memcmp(&ra.rows[k], &rb.rows[k], sizeof(double));
      expect(c, same, "%s: %d rows (%s) uninterrupted, %d rows (%s) resumed, not the same", st,
             ra.nrow, ra.reason, rb.nrow, rb.reason);
    }
    if (ea == 0) cell_record_free(&ra);
    if (eb == 0) cell_record_free(&rb);
  }
}

static void expect_same_run(cmd *c, const char *a, const char *b)
{
  expect_same_stages(c, a, b);
  static const char *const names[] = {"SN", "ST", "springback", "Rx", "Ry"};
  expect_same_results(c, a, b, names, sizeof names / sizeof names[0]);
}

/* A run stopped at any moment -- SIGINT, SIGKILL, and a kill of the resumed run itself --
 * goes on with --resume and ends with the uninterrupted run's every history value and
 * result, to the bit; the resumed run says what it goes on from; a damaged checkpoint is
 * said and not used (its stage starts again); nothing is left beside the output.  Before
 * issue 13 a kill lost the running stage and nothing continued. */
static void test_resume(void **state)
{
  tcase *t = *state;
  char u[160], k[160];
  path_in(t->dir, "u.h5", u, sizeof u);
  path_in(t->dir, "k.h5", k, sizeof k);
  cmd a;
  cmd_init(&a);
  cmd_args(&a, bin(), "run", LIFE24, "-o", u, "--quiet", (char *)NULL);
  a.timeout = 120;
  cmd_run(&a);
  expect_status(&a, CELL_EXIT_OK);
  finish(&a);
  const double T = a.seconds;
  cmd_free(&a);
  /* SIGINT at a third of the life: exit 130, the stage so far and its checkpoint kept */
  cmd b;
  cmd_init(&b);
  cmd_args(&b, bin(), "run", LIFE24, "--set", "run.checkpoint_every=0", "-o", k, "--quiet",
           (char *)NULL);
  b.timeout = 120;
  b.signal_at = T / 3;
  b.trigger_sig = SIGINT;
  cmd_run(&b);
  expect(&b, b.triggered, "SIGINT sent");
  expect_status(&b, CELL_EXIT_SIGNAL);
  expect_dir_is(&b, t->dir, "u.h5 u.xdmf k.h5 k.xdmf k.h5.resume");
  finish(&b);
  cmd_free(&b);
  /* resumed, and killed (SIGKILL) a little after it says where it goes on from (a kill
   * at a fixed time could come before that, on a loaded machine: 0.2 s once did) */
  cmd c;
  cmd_init(&c);
  cmd_args(&c, bin(), "run", "--resume", k, (char *)NULL);
  c.timeout = 120;
  c.trigger = "goes on from its checkpoint after increment";
  c.trigger_delay = T / 4;
  c.trigger_sig = SIGKILL;
  cmd_run(&c);
  expect(&c, c.triggered && c.signo == SIGKILL, "SIGKILL sent and taken (exit %d, signal %d)",
         c.status, c.signo);
  expect_err_has(&c, "goes on from its checkpoint after increment");
  finish(&c);
  cmd_free(&c);
  /* resumed to the end, from a damaged checkpoint: not used, the stage starts again */
  char ck[170];
  path_in(t->dir, "k.h5.resume", ck, sizeof ck);
  FILE *g = fopen(ck, "w");
  assert_non_null(g);
  fputs("not a checkpoint\n", g);
  fclose(g);
  cmd d;
  cmd_init(&d);
  cmd_args(&d, bin(), "run", "--resume", k, "--quiet", (char *)NULL);
  d.timeout = 120;
  cmd_run(&d);
  expect_status(&d, CELL_EXIT_OK);
  expect_err_has(&d, "is damaged (above): not used");
  expect_err_has(&d, "starts again from its start");
  expect_same_run(&d, u, k);
  expect_dir_is(&d, t->dir, "u.h5 u.xdmf k.h5 k.xdmf");
  finish(&d);
  cmd_free(&d);
  /* a complete run: nothing to go on with, the same results written again */
  cmd e;
  cmd_init(&e);
  cmd_args(&e, bin(), "run", "--resume", k, (char *)NULL);
  cmd_run(&e);
  expect_status(&e, CELL_EXIT_OK);
  expect_err_has(&e, "the run is complete");
  expect_same_run(&e, u, k);
  finish(&e);
  cmd_free(&e);
}

/* A probe alone, restarted from another run's ejected state (run --from FILE:ejection with
 * the probe as the scene's only stage), stopped by SIGINT with no checkpoint to use: --resume
 * starts the probe again from the ejected state and ends as the uninterrupted run, its
 * results with the copied stages' springback and contact radii; and --resume of the
 * complete file writes the same results again.  Before session 20 --resume read back only
 * the stages the scene lists: the probe started again from the undeformed cell (SN 0, at
 * once), and a complete run lost springback, Rx and Ry.  The probe's step is small, so
 * that SIGINT comes at its first increment; with 2e-5 the ejected state of session 22's
 * compaction took the probe through its 200 crack jumps to a stop (3.8 s), with 3e-5 it
 * ends in 1 s after 3 jumps. */
#define LIFE48 "studies/default.ini", "--set", "geometry.hoop_elements=48"
#define PROBE48 "--set", "run.stages=probe-normal", "--set", "probe.step=3e-5", "--set", \
                "solver.max_step=1"
static void test_resume_from(void **state)
{
  tcase *t = *state;
  char e[160], src[170], u[160], k[160], ck[170];
  path_in(t->dir, "e.h5", e, sizeof e);
  path_in(t->dir, "u.h5", u, sizeof u);
  path_in(t->dir, "k.h5", k, sizeof k);
  snprintf(src, sizeof src, "%s:ejection", e);
  snprintf(ck, sizeof ck, "%s.resume", k);
  cmd a, b, c, d, f;
  cmd_init(&a);
  cmd_args(&a, bin(), "run", LIFE48, "--set", "run.stages=compaction unloading ejection", "-o",
           e, "--quiet", (char *)NULL);
  a.timeout = 120;
  cmd_run(&a);
  expect_status(&a, CELL_EXIT_OK);
  finish(&a);
  cmd_free(&a);
  /* the probe, uninterrupted (1 s here), and stopped by SIGINT at its first increment */
  cmd_init(&b);
  cmd_args(&b, bin(), "run", LIFE48, "--from", src, PROBE48, "-o", u, "--quiet", (char *)NULL);
  b.timeout = 120;
  cmd_init(&c);
  cmd_args(&c, bin(), "run", LIFE48, "--from", src, PROBE48, "-o", k, "--monitor", (char *)NULL);
  c.timeout = 120;
  c.trigger = "probe-normal  "; /* its first --monitor line */
  c.trigger_stdout = 1;
  c.trigger_sig = SIGINT;
  cmd *both[] = {&b, &c};
  cmd_run_all(both, 2);
  expect_status(&b, CELL_EXIT_OK);
  expect(&c, c.triggered, "SIGINT sent");
  expect_status(&c, CELL_EXIT_SIGNAL);
  finish(&b);
  finish(&c);
  cmd_free(&b);
  cmd_free(&c);
  /* no checkpoint to go on from: a damaged one is not used */
  FILE *g = fopen(ck, "w");
  assert_non_null(g);
  fputs("not a checkpoint\n", g);
  fclose(g);
  static const char *const names[] = {"SN", "springback", "Rx", "Ry"};
  cmd_init(&d);
  cmd_args(&d, bin(), "run", "--resume", k, "--quiet", (char *)NULL);
  d.timeout = 120;
  cmd_run(&d);
  expect_status(&d, CELL_EXIT_OK);
  expect_err_has(&d, "stages done: compaction, unloading, ejection; probe-normal starts again");
  expect_same_stages(&d, u, k);
  expect_same_results(&d, u, k, names, sizeof names / sizeof names[0]);
  finish(&d);
  cmd_free(&d);
  /* complete: the same results again */
  cmd_init(&f);
  cmd_args(&f, bin(), "run", "--resume", k, "--quiet", (char *)NULL);
  cmd_run(&f);
  expect_status(&f, CELL_EXIT_OK);
  expect_err_has(&f, "the run is complete");
  expect_same_results(&f, u, k, names, sizeof names / sizeof names[0]);
  finish(&f);
  cmd_free(&f);
}

/* --resume of what cannot be resumed: exit 2 with a message, the file unchanged. */
static void test_resume_bad(void **state)
{
  tcase *t = *state;
  char missing[160], scene[160], out[160];
  path_in(t->dir, "none.h5", missing, sizeof missing);
  path_in(t->dir, "s.ini", scene, sizeof scene);
  path_in(t->dir, "r.h5", out, sizeof out);
  copy_file(MINIMAL, scene);
  struct {
    const char *args[6];
    const char *msg;
  } cases[] = {
      {{"--resume", missing}, "no such file"},
      {{"--resume", scene}, scene},
      {{"--resume", t->dir}, "not a regular file"},
      {{scene, "--resume", out}, "takes no scene"},
      {{"--resume", out, "--set", "geometry.hoop_elements=30"}, "takes no scene, -o, --set"},
  };
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    cmd c;
    cmd_init(&c);
    cmd_arg(&c, bin());
    cmd_arg(&c, "run");
    for (int j = 0; j < 6 && cases[i].args[j]; j++) cmd_arg(&c, cases[i].args[j]);
    cmd_run(&c);
    expect_status(&c, CELL_EXIT_INPUT);
    expect_err_has(&c, cases[i].msg);
    expect_dir_is(&c, t->dir, "s.ini");
    finish(&c);
    cmd_free(&c);
  }
  /* a run being written: one writer */
  cmd a, b;
  cmd_init(&a);
  cmd_init(&b);
  cmd_args(&a, bin(), "run", "studies/default.ini", "-o", out, "--set",
           "geometry.hoop_elements=120", "--set", "run.stages=compaction unloading", "--quiet",
           (char *)NULL);
  cmd_args(&b, bin(), "run", "--resume", out, (char *)NULL);
  a.timeout = 60;
  b.start_after = 1.0; /* the first run takes about 3 s alone */
  cmd *both[2] = {&a, &b};
  cmd_run_all(both, 2);
  expect(&b, a.seconds > b.start_after + b.seconds,
         "the first run (%.1f s) still running when the second ended", a.seconds);
  expect_status(&b, CELL_EXIT_INPUT);
  expect_err_has(&b, "is being written by another run");
  expect_status(&a, CELL_EXIT_OK);
  finish(&a);
  finish(&b);
  cmd_free(&a);
  cmd_free(&b);
}

/* ---- interruption ----------------------------------------------------------------------- */

/* A run long enough to be interrupted in its second stage: the first stage (compaction)
 * takes a fraction of a second, the second one (unloading, with a tiny step that may not
 * grow) several seconds.  SIGTERM goes out as soon as stderr reports the first stage
 * (printed after the stage is written).  The run must exit with CELL_EXIT_SIGNAL within a
 * few seconds and leave a file that `info` reads, holding the converged first stage (and
 * the interrupted one, stopped, if any).  When a run ends before the signal could reach
 * it (a solver faster than foreseen), the next, longer configuration is tried. */
static void test_interrupt(void **state)
{
  tcase *t = *state;
  static const char *const configs[][10] = {
      {"geometry.hoop_elements=24", "compaction.rd=0.90", "unloading.step=0.000001",
       "solver.max_step=1", "solver.max_increments=1000000", NULL},
      {"geometry.hoop_elements=60", "compaction.rd=0.90", "unloading.step=0.0000001",
       "solver.max_step=1", "solver.max_increments=1000000", NULL},
      {"geometry.hoop_elements=24", "compaction.rd=0.90", NULL},
  };
  const int nconfig = (int)(sizeof configs / sizeof configs[0]);
  char out[128];
  path_in(t->dir, "long.h5", out, sizeof out);
  for (int ci = 0; ci < nconfig; ci++) {
    remove(out);
    cmd c;
    cmd_init(&c);
    cmd_args(&c, bin(), "run", "studies/default.ini", "-o", out, (char *)NULL);
    for (int j = 0; configs[ci][j]; j++) cmd_args(&c, "--set", configs[ci][j], (char *)NULL);
    c.trigger = "cellwork: compaction: ";
    c.trigger_sig = SIGTERM;
    c.after_trigger = 5; /* seconds allowed from the signal to the exit */
    c.timeout = 20;
    cmd_run(&c);
    int too_fast = !c.timed_out && c.exited && c.status != CELL_EXIT_SIGNAL &&
                   !strstr(err_of(&c), "interrupted") &&
                   (!c.triggered || c.status == CELL_EXIT_OK || c.status == CELL_EXIT_STOPPED);
    if (too_fast && ci + 1 < nconfig && strstr(err_of(&c), "cellwork: compaction: ")) {
      cmd_free(&c); /* ended before the signal reached it: try a longer run */
      continue;
    }
    expect(&c, c.triggered, "stderr reporting the first stage (\"%s\") within %.0f s",
           c.trigger, c.timeout);
    expect_status(&c, CELL_EXIT_SIGNAL);
    expect(&c, !c.triggered || c.seconds - c.trigger_at <= c.after_trigger,
           "the exit within %.0f s of SIGTERM", c.after_trigger);
    expect_err_has(&c, "interrupted");
    expect_out_empty(&c);
    finish(&c);
    cmd_free(&c);

    json_summary js;
    info_json(out, &js);
    int k = js_find(&js, "compaction"), u = js_find(&js, "unloading");
    int ok = k == 0 && !strcmp(js.status[k], "converged") && js.rows[k] > 0 &&
             fabs(js.last_rd[k] - 0.90) <= RD_TOL;
    if (u >= 0)
      ok &= u == 1 && js.nstage == 2 && !strcmp(js.status[u], "stopped") &&
            strstr(js.reason[u], "interrupted") != NULL;
    else
      ok &= js.nstage == 1;
    if (!ok) {
      print_error("interrupted run %s: expected compaction, converged at RD 0.90, and at most "
                  "the interrupted unloading (stopped, \"interrupted\"); info --json gave:\n%s",
                  out, js.text);
      fail();
    }
    return;
  }
}

/* ---- version and keys -------------------------------------------------------------------- */

static void test_version(void **state)
{
  (void)state;
  cmd c;
  cmd_init(&c);
  cmd_args(&c, bin(), "version", (char *)NULL);
  cmd_run(&c);
  expect_status(&c, CELL_EXIT_OK);
  char want[128];
  snprintf(want, sizeof want, "cellwork %s (commit %s)\n", CELLWORK_VERSION, cell_commit());
  expect(&c, !strcmp(out_of(&c), want), "stdout \"cellwork VERSION (commit COMMIT)\\n\"");
  expect(&c, err_of(&c)[0] == '\0', "nothing on stderr");
  finish(&c);
  cmd_free(&c);
}

static void test_keys(void **state)
{
  (void)state;
  cmd c;
  cmd_init(&c);
  cmd_args(&c, bin(), "keys", (char *)NULL);
  cmd_run(&c);
  expect_status(&c, CELL_EXIT_OK);
  const char *o = out_of(&c);
  expect(&c, !strncmp(o, "| key |", 7), "a Markdown table starting \"| key |\"");
  expect(&c, strstr(o, "\n|---|") != NULL, "a separator row \"|---|...\" after the header");
  expect(&c, strstr(o, "| `geometry.radius` |") != NULL, "a row for geometry.radius");
  expect(&c, strstr(o, "| `run.stages` |") != NULL, "a row for run.stages");
  /* every line is a table row */
  int rows_ok = o[0] != '\0';
  for (const char *l = o; *l;) {
    const char *e = strchr(l, '\n');
    size_t n = e ? (size_t)(e - l) : strlen(l);
    if (n < 2 || l[0] != '|' || l[n - 1] != '|') rows_ok = 0;
    l += n + (e ? 1 : 0);
  }
  expect(&c, rows_ok, "every line of stdout a table row (starting and ending with '|')");
  finish(&c);
  cmd_free(&c);
}

/* --monitor: one line per step decision on stdout, the stage's own; as many accepted
 * increments as the file's history has rows past the start; one "end" line with the
 * stage's reason.  info --json names the end ("target_rd") and the stepper's counts;
 * `report` gives the header and one line with the scene's N and the stage. */
static void test_monitor_report(void **state)
{
  tcase *t = *state;
  char out[128];
  path_in(t->dir, "mon.h5", out, sizeof out);
  cmd c;
  cmd_init(&c);
  cmd_args(&c, bin(), "run", MINIMAL, "-o", out, TINY_SETS, "--set", "run.stages=compaction",
           "--quiet", "--monitor", (char *)NULL);
  c.timeout = 30;
  cmd_run(&c);
  expect_status(&c, CELL_EXIT_OK);
  int accepted = 0, ends = 0, others = 0, rejected = 0;
  const char *o = out_of(&c), *end_line = "";
  for (const char *l = o; *l;) {
    const char *e = strchr(l, '\n');
    size_t n = e ? (size_t)(e - l) : strlen(l);
    char line[512];
    snprintf(line, sizeof line, "%.*s", (int)(n < sizeof line ? n : sizeof line - 1), l);
    char stage[32], kind[32];
    int inc;
    if (sscanf(line, "%31s %d %31s", stage, &inc, kind) != 3 || strcmp(stage, "compaction"))
      others++;
    else if (!strcmp(kind, "accept") || !strcmp(kind, "landed")) accepted++;
    else if (!strcmp(kind, "reject")) rejected++;
    else if (!strcmp(kind, "end")) ends++, end_line = l;
    l += n + (e ? 1 : 0);
  }
  json_summary js;
  info_json(out, &js);
  expect(&c, others == 0, "every stdout line \"compaction INC KIND ...\"");
  expect(&c, ends == 1 && strstr(end_line, "target relative density reached"),
         "one end line with the reason");
  expect(&c, js.nstage == 1 && accepted == js.rows[0] - 1,
         "one accept line per increment (%d lines, %d rows)", accepted, js.rows[0]);
  finish(&c);
  cmd_free(&c);

  cmd p;
  cmd_init(&p);
  cmd_args(&p, bin(), "info", out, "--json", (char *)NULL);
  cmd_run(&p);
  expect_status(&p, CELL_EXIT_OK);
  expect(&p, strstr(out_of(&p), "\"end\": \"target_rd\"") != NULL, "\"end\": \"target_rd\"");
  /* the one count a compaction may take: the increment over the onset of yield redone
   * shorter (control_disp.c, plastic_reject), as often as the monitor said "reject" (once
   * with compaction.step 5e-4, never with 0.002) */
  char counts[200];
  snprintf(counts, sizeof counts,
           "\"counts\": {\"crack_jumps\": 0, \"crack_tips\": 0, \"to_arc\": 0, "
           "\"to_displacement\": 0, \"rejects\": %d}, \"crack_tip_shares\": 0,",
           rejected);
  expect(&p, strstr(out_of(&p), counts) != NULL,
         "the stepper's counts: no crack jumps, tips or switches, the monitor's %d rejects, "
         "and no fracture energy removed at crack tips", rejected);
  finish(&p);
  cmd_free(&p);

  cmd r;
  cmd_init(&r);
  cmd_args(&r, bin(), "report", out, (char *)NULL);
  cmd_run(&r);
  expect_status(&r, CELL_EXIT_OK);
  expect(&r, count_lines(out_of(&r)) == 2 &&
                 !strncmp(out_of(&r), "file,geometry.hoop_elements,", 28) &&
                 strstr(out_of(&r), ",SN,ST,") && strstr(out_of(&r), ",12,") &&
                 strstr(out_of(&r), ",\"compaction\"\n"),
         "a header and one line: N = 12, the stage compaction");
  finish(&r);
  cmd_free(&r);
}

/* --monitor=newton: the step decisions and, before each, one line per Newton iterate.  Each
 * Newton solve starts at iteration 0; an accepted increment's last iterate is converged
 * (|r| at most the default solver.tol_force, 1e-5 in cell/scene.c) and its iteration number
 * is the accept line's count; a release, backtrack or patch line (the predictor's local
 * correction) adds no iteration (the same number as the line before it); an update line
 * names its largest nodal move in half elements, consistent with its length; a patch line
 * its local Newton's updates. */
static void test_monitor_newton(void **state)
{
  tcase *t = *state;
  char out[128];
  path_in(t->dir, "monn.h5", out, sizeof out);
  cmd c;
  cmd_init(&c);
  cmd_args(&c, bin(), "run", MINIMAL, "-o", out, TINY_SETS, "--set", "run.stages=compaction",
           "--quiet", "--monitor=newton", (char *)NULL);
  c.timeout = 30;
  cmd_run(&c);
  expect_status(&c, CELL_EXIT_OK);
  int accepted = 0, newton = 0, bad = 0, last_it = -1, prev_it = -1, patches = 0;
  double last_r = INFINITY;
  for (const char *l = out_of(&c); *l;) {
    const char *e = strchr(l, '\n');
    size_t n = e ? (size_t)(e - l) : strlen(l);
    char line[512], stage[32], kind[32], led[32];
    snprintf(line, sizeof line, "%.*s", (int)(n < sizeof line ? n : sizeof line - 1), l);
    int inc, it;
    double r;
    if (sscanf(line, "%31s %d %31s", stage, &inc, kind) != 3) {
      bad++;
    } else if (!strcmp(kind, "newton")) {
      newton++;
      if (sscanf(line, "%*s %*d newton it %d |r| %lf %31s", &it, &r, led) != 3) bad++;
      else {
        if (strcmp(led, "update") && strcmp(led, "backtrack") && strcmp(led, "release") &&
            strcmp(led, "patch"))
          bad++;
        if (strcmp(led, "update") && it != prev_it) bad++;           /* no new iteration */
        if (!strcmp(led, "update") && it != 0 && it != prev_it + 1) bad++;
        if (!strcmp(led, "update") && it > 0) {
          /* the update's largest nodal move in half elements: a full update moved no node
           * by more than the limit; a shortened one is cut to exactly that (position
           * control, this run's only constraint).  lim: update_limit of solver_opts.c
           * (compaction has no damage) */
          const double lim = 0.25;
          double s, reach;
          int node;
          const char *ps = strstr(line, " s "), *pd = strstr(line, "  du ");
          if (!ps || !pd || sscanf(ps, " s %lf", &s) != 1 ||
              sscanf(pd, "  du %lf h/2 node %d", &reach, &node) != 2 || node < 0)
            bad++;
          else if (s >= 1 ? reach > 1.005 * lim : fabs(s - lim / reach) > 6e-4)
            bad++;
        }
        /* a patch line names its local Newton's updates: 0 to patch_iterations (8) */
        if (!strcmp(led, "patch")) {
          int k = -1;
          const char *pl = strstr(line, "  local ");
          patches++;
          if (!pl || sscanf(pl, "  local %d", &k) != 1 || k < 0 || k > 8) bad++;
        }
        prev_it = last_it = it;
        last_r = r;
      }
    } else if (!strcmp(kind, "accept") || !strcmp(kind, "landed")) {
      accepted++;
      const char *p = strstr(line, " iterations");
      int its = -1;
      while (p && p > line && p[-1] == ' ') p--;
      while (p && p > line && p[-1] >= '0' && p[-1] <= '9') p--;
      if (p) its = atoi(p);
      if (!(last_r <= 1e-5) || its != last_it) bad++;
      last_it = -1, last_r = INFINITY;
    }
    l += n + (e ? 1 : 0);
  }
  expect(&c, accepted > 0 && newton > accepted && patches > 0,
         "%d accepted increments, %d Newton lines, %d patch lines", accepted, newton, patches);
  expect(&c, bad == 0, "every line well formed and consistent (%d not)", bad);
  finish(&c);
  cmd_free(&c);
}

/* `cellwork bench` refuses a bad group, spread or --set with exit 2, one line naming it on
 * stderr and no case run (nothing on stdout): a typo in a lever must not cost a bench. */
static void test_bench_usage(void **state)
{
  (void)state;
  static const char *const bad[][4] = {
      {"--only", "nope", NULL, NULL},          {"--spread", "0", NULL, NULL},
      {"--spread", "6", NULL, NULL},           {"--spread", "2x", NULL, NULL},
      {"--set", "nokey", NULL, NULL},          {"--set", "foo.bar=1", NULL, NULL},
      {"--set", "solver.tol_force=-1", NULL, NULL},
      {"--spread", "2", "--set", "solver.krylov_rtol=1e-9"},
  };
  static const char *const named[] = {"nope", "--spread 0", "--spread 6", "--spread 2x", "nokey",
                                      "foo", "tol_force", "krylov_rtol"};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    cmd c;
    cmd_init(&c);
    cmd_args(&c, bin(), "bench", bad[i][0], bad[i][1], bad[i][2], bad[i][3], (char *)NULL);
    c.timeout = 30;
    cmd_run(&c);
    expect_status(&c, 2);
    expect(&c, out_of(&c)[0] == '\0', "nothing on stdout (no case ran)");
    expect(&c, strstr(err_of(&c), named[i]) != NULL, "stderr names %s", named[i]);
    finish(&c);
    cmd_free(&c);
  }
}

/* ---- main ------------------------------------------------------------------------------- */

#define T(f) cmocka_unit_test_setup_teardown(f, setup, teardown)

int main(void)
{
  signal(SIGPIPE, SIG_IGN); /* a child that exits early must not kill us through its stdin */
  if (access(bin(), X_OK) != 0) {
    fprintf(stderr, "test_cli: %s is not an executable (set CELLWORK_BIN; run from the "
            "project root)\n", bin());
    return 1;
  }
  /* Under `make asan` the binary carries LeakSanitizer, and gmsh 4.8 leaks the quads of
   * its own recombination (see tests/cell/test_mesh.c): suppress that one leak in the
   * children, so that any other leak still fails the command. */
  char supp[64] = "";
  if (!getenv("LSAN_OPTIONS")) {
    snprintf(supp, sizeof supp, "/tmp/cellwork_cli_lsan_XXXXXX");
    int fd = mkstemp(supp);
    if (fd >= 0) {
      static const char rule[] = "leak:recombineIntoQuads\n";
      ssize_t w = write(fd, rule, sizeof rule - 1);
      close(fd);
      char opt[128];
      snprintf(opt, sizeof opt, "suppressions=%s:print_suppressions=0", supp);
      if (w == (ssize_t)(sizeof rule - 1)) setenv("LSAN_OPTIONS", opt, 1);
    } else {
      supp[0] = '\0';
    }
  }
  const struct CMUnitTest tests[] = {
      T(test_version),
      T(test_keys),
      T(test_bad_count),
      T(test_bad_arguments),
      T(test_bad_overrides),
      T(test_endless_scene),
      T(test_mesh),
      T(test_run_tiny),
      T(test_info_json),
      T(test_history_csv),
      T(test_profile_csv),
      T(test_missing_stage_increment),
      T(test_profile_increment_overflow),
      T(test_bad_from),
      T(test_from_restart),
      T(test_from_same_file_other_name),
      T(test_no_convergence),
      T(test_monitor_report),
      T(test_monitor_newton),
      T(test_bench_usage),
      T(test_interrupt),
      T(test_out_paths),
      T(test_one_writer),
      T(test_reader_holds),
      T(test_from_bad_values),
      T(test_signal_in_setup),
      T(test_resume),
      T(test_resume_from),
      T(test_resume_bad),
  };
  /* CW_TEST_FILTER=test_resume*: only the tests of that name (cmocka's wildcards) */
  if (getenv("CW_TEST_FILTER")) cmocka_set_test_filter(getenv("CW_TEST_FILTER"));
  int failed = cmocka_run_group_tests_name("cli", tests, NULL, NULL);

  /* One test per bad scene (the list is read from the directory now). */
  bad_list = bad_scenes(&bad_n);
  if (bad_n > 0) {
    struct CMUnitTest *bad = calloc((size_t)bad_n, sizeof *bad);
    if (!bad) return failed + 1;
    for (int i = 0; i < bad_n; i++) {
      bad[i].name = bad_list[i].scene + sizeof BAD_DIR; /* the file name */
      bad[i].test_func = test_bad_scene;
      bad[i].teardown_func = bad_teardown;
      bad[i].initial_state = &bad_list[i];
    }
    failed += _cmocka_run_group_tests("cli_bad", bad, (size_t)bad_n, bad_setup, NULL);
    free(bad);
  }
  for (int i = 0; i < bad_n; i++) {
    cmd_free(&bad_list[i].c);
    rm_tree(bad_list[i].dir);
    free((char *)bad_list[i].scene);
  }
  free(bad_list);
  tiny_cleanup();
  if (supp[0]) remove(supp);
  return failed;
}

/* output_txn.c -- how an output file changes: one writer, and every change whole or not
 * at all (issue 13; see output.h).
 *
 * The writer's lock.  A run holds an exclusive flock on OUT.lock beside its output for
 * its whole life; a second run on the same output finds it held and is refused.  Not the
 * output itself: HDF5 (1.10.7 on) takes its own flock on the files it opens, shared for
 * readers, so an exclusive lock there would keep every reader out, and the output's
 * inode changes at every change (below), which a lock on it would not survive.  The lock
 * file is removed when the writer ends; one left by a killed run is taken over (flock dies
 * with its process).  The unlink-and-recreate race (a second run opening the old lock
 * file just before the first unlinks it) is closed by checking, once locked, that the
 * path still names the locked inode.
 *
 * The changes.  Each write (the creation, a stage, the results, a copied stage, the
 * validation) copies the output to OUT.part, changes the copy and renames it over the
 * output (POSIX rename is atomic).  A reader (`info`, h5py, ParaView) that opened the
 * output keeps the version it opened -- complete, and unaffected by the writer -- and one
 * that opens it later sees the new version whole.  The writer never opens the output
 * through HDF5 for writing, so no reader's lock can make it fail (defect 6 of issue 13:
 * h5py holding the file made the next stage's H5Fopen fail), and a kill or a full disk in
 * mid-write leaves the last complete version (the .part is removed, or replaced by the
 * next run).  HDF5's SWMR mode was the other candidate: it cannot add groups or
 * attributes once a reader may be attached, and a stage is a new group.  The copy costs
 * a read and a write of the file per change: 5 MB at N = 360 to RD 0.90, a few ms. */
#define _GNU_SOURCE /* O_CLOEXEC, flock */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cw_err.h"
#include "output_impl.h"

int cell_out_sibling(const char *path, const char *suffix, char *buf, size_t n)
{
  int w = snprintf(buf, n, "%s%s", path, suffix);
  if (w < 0 || (size_t)w >= n) return CW_ERROR(CW_ERR_INPUT, "%s: path too long", path);
  return 0;
}

/* ---- the writer's lock ------------------------------------------------------------ */

int cell_out_lock(const char *path, cell_out_lock_t *lk)
{
  lk->fd = -1;
  CW_CALL(cell_out_sibling(path, ".lock", lk->path, sizeof lk->path));
  for (int attempt = 0; attempt < 8; attempt++) {
    int fd = open(lk->path, O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0)
      return CW_ERROR(CW_ERR_INPUT, "%s: cannot create the lock file %s: %s", path, lk->path,
                      strerror(errno));
    if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
      int e = errno;
      char who[32] = "";
      ssize_t k = read(fd, who, sizeof who - 1);
      who[k > 0 ? k : 0] = 0;
      who[strcspn(who, "\n")] = 0;
      close(fd);
      if (e == EWOULDBLOCK)
        return CW_ERROR(CW_ERR_INPUT, "%s is being written by another run%s%s (its lock %s "
                        "is held): one writer per output", path, who[0] ? ", pid " : "", who,
                        lk->path);
      return CW_ERROR(CW_ERR_IO, "%s: cannot lock %s: %s", path, lk->path, strerror(e));
    }
    struct stat a, b;
    if (fstat(fd, &a) == 0 && stat(lk->path, &b) == 0 && a.st_dev == b.st_dev &&
        a.st_ino == b.st_ino) {
      char pid[32];
      int w = snprintf(pid, sizeof pid, "%ld\n", (long)getpid());
      if (ftruncate(fd, 0) == 0 && write(fd, pid, (size_t)w) == w) { /* for the message */ }
      lk->fd = fd;
      return 0;
    }
    close(fd); /* the file was unlinked by its last holder after we opened it: again */
  }
  return CW_ERROR(CW_ERR_IO, "%s: the lock file %s keeps being replaced", path, lk->path);
}

void cell_out_unlock(cell_out_lock_t *lk)
{
  if (lk->fd < 0) return;
  unlink(lk->path); /* while still held: the next writer creates a fresh one */
  close(lk->fd);
  lk->fd = -1;
}

/* ---- the changes ------------------------------------------------------------------ */

/* Close an HDF5 file, its open objects first.  A failed H5Fclose (a flush on a full disk)
 * leaves the identifier open, and HDF5's exit-time cleanup used to retry the flush, loop
 * ("infinite loop closing library") and crash (defect 1 of issue 13): main() calls
 * H5dont_atexit, and the failure is reported here, where the caller removes the copy. */
static int fclose_all(hid_t f)
{
  ssize_t n = H5Fget_obj_count(f, H5F_OBJ_ALL | H5F_OBJ_LOCAL);
  if (n > 1) {
    hid_t *ids = malloc((size_t)n * sizeof *ids);
    if (ids) {
      ssize_t k = H5Fget_obj_ids(f, (H5F_OBJ_ALL & ~H5F_OBJ_FILE) | H5F_OBJ_LOCAL, (size_t)n, ids);
      for (ssize_t i = 0; i < k; i++) cell_h5_close(ids[i]);
      free(ids);
    }
  }
  return H5Fclose(f) < 0 ? -1 : 0;
}

int cell_out_fclose(const char *path, hid_t f)
{
  if (f < 0 || fclose_all(f) == 0) return 0;
  return CW_ERROR(CW_ERR_IO, "%s: HDF5 could not close the file (a full disk?)", path);
}

/* Copy file src to dst (created or truncated), synced: the working copy of a change. */
static int copy_file(const char *src, const char *dst)
{
  int rc = 0, in = -1, out = -1;
  char *buf = NULL;
  const size_t nb = 1 << 20;
  if ((in = open(src, O_RDONLY | O_CLOEXEC)) < 0)
    FAIL(CW_ERROR(CW_ERR_IO, "%s: cannot read: %s", src, strerror(errno)));
  if ((out = open(dst, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644)) < 0)
    FAIL(CW_ERROR(CW_ERR_IO, "%s: cannot write: %s", dst, strerror(errno)));
  if (!(buf = malloc(nb))) FAIL(CW_ERROR(CW_ERR_MEM, "out of memory (%zu bytes)", nb));
  for (;;) {
    ssize_t k = read(in, buf, nb);
    if (k < 0 && errno == EINTR) continue;
    if (k < 0) FAIL(CW_ERROR(CW_ERR_IO, "%s: read failed: %s", src, strerror(errno)));
    if (k == 0) break;
    for (ssize_t off = 0; off < k;) {
      ssize_t w = write(out, buf + off, (size_t)(k - off));
      if (w < 0 && errno == EINTR) continue;
      if (w < 0) FAIL(CW_ERROR(CW_ERR_IO, "%s: write failed: %s", dst, strerror(errno)));
      off += w;
    }
  }
  if (fsync(out) != 0) FAIL(CW_ERROR(CW_ERR_IO, "%s: sync failed: %s", dst, strerror(errno)));
done:
  free(buf);
  if (in >= 0) close(in);
  if (out >= 0 && close(out) != 0 && rc == 0)
    rc = CW_ERROR(CW_ERR_IO, "%s: write failed: %s", dst, strerror(errno));
  return rc;
}

static int sync_path(const char *path, int dir)
{
  int fd = open(path, (dir ? O_RDONLY | O_DIRECTORY : O_RDWR) | O_CLOEXEC);
  if (fd < 0) return -1;
  int e = fsync(fd);
  close(fd);
  return e;
}

int cell_out_txn_begin(const char *path, int create, cell_out_txn *t)
{
  int rc = 0;
  t->f = -1;
  t->path = path;
  CW_CALL(cell_out_sibling(path, ".part", t->part, sizeof t->part));
  if (create) {
    if ((t->f = H5Fcreate(t->part, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT)) < 0)
      FAIL(CW_ERROR(CW_ERR_IO, "%s: HDF5 could not create the file (its working copy %s)",
                    path, t->part));
    return 0;
  }
  /* the file must be one of ours before it is copied */
  hid_t f = -1;
  CW_CALL(cell_out_open(path, 0, &f));
  CW_CALL(cell_out_fclose(path, f));
  TRY(copy_file(path, t->part));
  if ((t->f = H5Fopen(t->part, H5F_ACC_RDWR, H5P_DEFAULT)) < 0)
    FAIL(CW_ERROR(CW_ERR_IO, "%s: HDF5 could not open the file for writing (its working "
                  "copy %s)", path, t->part));
done:
  if (rc < 0) remove(t->part);
  return rc;
}

void cell_out_txn_abort(cell_out_txn *t)
{
  if (t->f >= 0) {
    /* the close is part of throwing the copy away: its failure tells nothing more */
    cell_h5_quiet q;
    cell_h5_quiet_begin(&q);
    fclose_all(t->f);
    cell_h5_quiet_end(&q);
  }
  t->f = -1;
  remove(t->part);
}

int cell_out_txn_commit(cell_out_txn *t)
{
  int rc = cell_out_fclose(t->part, t->f);
  t->f = -1;
  if (rc == 0 && sync_path(t->part, 0) != 0)
    rc = CW_ERROR(CW_ERR_IO, "%s: sync failed: %s", t->part, strerror(errno));
  if (rc == 0 && rename(t->part, t->path) != 0)
    rc = CW_ERROR(CW_ERR_IO, "cannot rename %s to %s: %s", t->part, t->path, strerror(errno));
  if (rc < 0) {
    remove(t->part);
    return rc;
  }
  /* the rename itself made durable: the directory's entry */
  char dir[PATH_MAX];
  const char *slash = strrchr(t->path, '/');
  if (slash && (size_t)(slash - t->path) < sizeof dir) {
    memcpy(dir, t->path, (size_t)(slash - t->path));
    dir[slash - t->path] = 0;
    sync_path(slash == t->path ? "/" : dir, 1);
  } else if (!slash) {
    sync_path(".", 1);
  }
  /* the XDMF from the complete file: it never names a stage the file does not hold */
  return t->plain ? 0 : cell_output_write_xdmf(t->path);
}

/* Test-only LD_PRELOAD shim: lets the real libserialport 0.1.1 enumerate a fake /sys/class/tty.
 *
 * With UWBFUSE_FAKE_SYSFS=DIR set, every path under /sys/class/tty is looked up under
 * DIR/class/tty instead, in the calls libserialport 0.1.1 makes there (its linux.c and
 * sp_get_port_by_name): opendir (then readdir_r on that DIR*), __lxstat/lstat, readlink and
 * fopen. The test builds DIR as a copy of sysfs's shape, with relative symlinks
 * (class/tty/ttyACM0 -> ../../devices/.../tty/ttyACM0, its device -> ../../../1-2:1.0), so the
 * kernel itself resolves ".../device/../idVendor" inside DIR as it would inside /sys.
 * libserialport probes a tty whose sysfs link names serial8250 by opening /dev/NAME; /dev/tty*
 * opens are looked up under DIR/dev, which the test never creates, so such a phantom port is
 * skipped whatever the host's /dev holds. Without the variable every call goes to libc untouched.
 * Never linked into the product: tests/transport/CMakeLists.txt builds it as a MODULE and
 * preloads it for transport.ports only. */
#define _GNU_SOURCE
#include <dirent.h>
#include <dlfcn.h>
#include <fcntl.h>
#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static const char kTtyClass[] = "/sys/class/tty";
static const char kDevTty[] = "/dev/tty";

static int has_prefix(const char* path, const char* prefix, size_t n) { return path && strncmp(path, prefix, n) == 0; }

/* The fake path for PATH in BUF, or PATH itself when it is not redirected (or too long to be). */
static const char* redirect(const char* path, char* buf, size_t size) {
  const char* root = getenv("UWBFUSE_FAKE_SYSFS");
  if (!root || !path) return path;
  const char* rest = NULL;
  const char* sub = NULL;
  /* "/sys/class/tty" itself or below it, not "/sys/class/ttyX". */
  if (has_prefix(path, kTtyClass, sizeof kTtyClass - 1) &&
      (path[sizeof kTtyClass - 1] == 0 || path[sizeof kTtyClass - 1] == '/')) {
    sub = "/class/tty";
    rest = path + sizeof kTtyClass - 1;
  } else if (has_prefix(path, kDevTty, sizeof kDevTty - 1) && path[sizeof kDevTty - 1] != 0) {
    sub = "/dev/tty";
    rest = path + sizeof kDevTty - 1;
  } else {
    return path;
  }
  const int n = snprintf(buf, size, "%s%s%s", root, sub, rest);
  return n > 0 && (size_t)n < size ? buf : path;
}

/* glibc >= 2.33 and an unfortified build no longer declare these two; libserialport 0.1.1 calls them. */
int __lxstat(int ver, const char* path, struct stat* st);
int __open_2(const char* path, int flags);

/* The next definition of NAME (libc's, or a sanitizer's interceptor), looked up once. */
#define REAL(name) \
  static __typeof__(&name) real_##name; \
  if (!real_##name) *(void**)&real_##name = dlsym(RTLD_NEXT, #name)

DIR* opendir(const char* path) {
  REAL(opendir);
  char buf[PATH_MAX];
  return real_opendir(redirect(path, buf, sizeof buf));
}

/* glibc < 2.33 builds of libserialport (Debian's 0.1.1) call __lxstat; newer ones lstat. */
int __lxstat(int ver, const char* path, struct stat* st) {
  REAL(__lxstat);
  char buf[PATH_MAX];
  return real___lxstat(ver, redirect(path, buf, sizeof buf), st);
}

int lstat(const char* path, struct stat* st) {
  REAL(lstat);
  char buf[PATH_MAX];
  return real_lstat(redirect(path, buf, sizeof buf), st);
}

ssize_t readlink(const char* path, char* out, size_t size) {
  REAL(readlink);
  char buf[PATH_MAX];
  return real_readlink(redirect(path, buf, sizeof buf), out, size);
}

FILE* fopen(const char* path, const char* mode) {
  REAL(fopen);
  char buf[PATH_MAX];
  return real_fopen(redirect(path, buf, sizeof buf), mode);
}

int open(const char* path, int flags, ...) {
  REAL(open);
  mode_t mode = 0;
  if (flags & (O_CREAT | O_TMPFILE)) {
    va_list ap;
    va_start(ap, flags);
    mode = va_arg(ap, mode_t);
    va_end(ap);
  }
  char buf[PATH_MAX];
  return real_open(redirect(path, buf, sizeof buf), flags, mode);
}

/* What open() compiles to under _FORTIFY_SOURCE when the flags are not a constant. */
int __open_2(const char* path, int flags) {
  REAL(__open_2);
  char buf[PATH_MAX];
  return real___open_2(redirect(path, buf, sizeof buf), flags);
}

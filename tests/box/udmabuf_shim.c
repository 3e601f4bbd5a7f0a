/* udmabuf_shim: a stand-in for /dev/udmabuf, LD_PRELOADed into the daemon
 * in the virtual-camera test (tests/box/virtual_camera_check).
 *
 * libcamera's virtual pipeline handler allocates its frame buffers through a
 * dma-buf provider: /dev/dma_heap/* or, failing that, /dev/udmabuf, which
 * turns a sealed memfd into a dma-buf. The build and test machines' kernel
 * has neither. This library answers open("/dev/udmabuf") with a descriptor
 * of its own and UDMABUF_CREATE on it with a duplicate of the memfd itself:
 * libcamera then maps and fills the memfd as it would the dma-buf. The
 * dma-buf ioctls that follow (naming the buffer, cache syncs) fail on a memfd
 * with ENOTTY and mean nothing for one: they are answered with success.
 * Nothing else is changed. Not part of the box: the box has /dev/dma_heap. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <fcntl.h>
#include <errno.h>
#include <linux/dma-buf.h>
#include <linux/udmabuf.h>
#include <stdarg.h>
#include <string.h>
#include <sys/ioctl.h>
#include <unistd.h>

static const char kUdmabuf[] = "/dev/udmabuf";
/* the descriptors handed out for /dev/udmabuf (one per allocator: each
 * camera opens its own) */
enum { kMaxFd = 4096 };
static unsigned char is_shim_fd[kMaxFd];

typedef int (*open_fn)(const char*, int, ...);
typedef int (*ioctl_fn)(int, unsigned long, ...);

static int open_as(const char* symbol, const char* path, int flags, mode_t mode) {
  if (strcmp(path, kUdmabuf) == 0) {
    int fd = ((open_fn)dlsym(RTLD_NEXT, "open"))("/dev/null", O_RDWR | (flags & O_CLOEXEC));
    if (fd >= 0 && fd < kMaxFd) is_shim_fd[fd] = 1;
    return fd;
  }
  return ((open_fn)dlsym(RTLD_NEXT, symbol))(path, flags, mode);
}

int open(const char* path, int flags, ...) {
  va_list ap;
  va_start(ap, flags);
  mode_t mode = (flags & (O_CREAT | O_TMPFILE)) ? va_arg(ap, mode_t) : 0;
  va_end(ap);
  return open_as("open", path, flags, mode);
}

int open64(const char* path, int flags, ...) {
  va_list ap;
  va_start(ap, flags);
  mode_t mode = (flags & (O_CREAT | O_TMPFILE)) ? va_arg(ap, mode_t) : 0;
  va_end(ap);
  return open_as("open64", path, flags, mode);
}

int ioctl(int fd, unsigned long request, ...) {
  va_list ap;
  va_start(ap, request);
  void* arg = va_arg(ap, void*);
  va_end(ap);
  if (fd >= 0 && fd < kMaxFd && is_shim_fd[fd] && request == UDMABUF_CREATE) {
    const struct udmabuf_create* c = arg;
    return fcntl((int)c->memfd, (c->flags & UDMABUF_FLAGS_CLOEXEC) ? F_DUPFD_CLOEXEC : F_DUPFD, 0);
  }
  const int r = ((ioctl_fn)dlsym(RTLD_NEXT, "ioctl"))(fd, request, arg);
  if (r < 0 && errno == ENOTTY && _IOC_TYPE(request) == DMA_BUF_BASE) return 0; /* a dma-buf ioctl on a memfd */
  return r;
}

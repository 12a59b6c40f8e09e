/*
 * loopback_bind.c: keep a process's listening sockets on 127.0.0.1 (Linux, LD_PRELOAD).
 *
 * liblsl binds every outlet's TCP data server and UDP time server to the IPv4 wildcard
 * address (0.0.0.0) whatever lsl_api.cfg says. Preloaded, this library turns any bind() to
 * 0.0.0.0 into a bind() to 127.0.0.1 (same port) and leaves every other bind() alone, so
 * that, together with kinelab/lsl_loopback.cfg (discovery on 127.0.0.1), no socket of the
 * process is reachable from, or talks to, another machine.
 *
 * Build and use (kinelab's live LSL tests do this in a temporary folder):
 *   cc -shared -fPIC -O2 -o loopback_bind.so tools/loopback_bind.c -ldl
 *   LD_PRELOAD=$PWD/loopback_bind.so kinelab replay FILE --lsl NAME
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <netinet/in.h>
#include <string.h>
#include <sys/socket.h>

typedef int (*bind_fn)(int, const struct sockaddr *, socklen_t);

int bind(int fd, const struct sockaddr *addr, socklen_t len)
{
    static bind_fn real_bind;
    if (!real_bind)
        real_bind = (bind_fn)dlsym(RTLD_NEXT, "bind");
    if (addr && addr->sa_family == AF_INET && len >= (socklen_t)sizeof(struct sockaddr_in)) {
        struct sockaddr_in in;
        memcpy(&in, addr, sizeof in);
        if (in.sin_addr.s_addr == htonl(INADDR_ANY)) {
            in.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
            return real_bind(fd, (const struct sockaddr *)&in, sizeof in);
        }
    }
    return real_bind(fd, addr, len);
}

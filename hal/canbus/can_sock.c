#include "hal/canbus/can_sock.h"

#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

static int fail(const can_sock_t *s, const char *what)
{
    int e = errno;
    fprintf(stderr, "can_sock: %s: %s: %s\n", s->ifname, what, strerror(e));
    return -e;
}

int can_sock_open(can_sock_t *s, const char *ifname, const can_sock_filter_t *filters,
                  int n_filters, bool err_frames)
{
    memset(s, 0, sizeof *s);
    s->fd = -1;
    if (ifname == NULL || strlen(ifname) >= sizeof s->ifname || strlen(ifname) >= IFNAMSIZ ||
        n_filters < 0 || n_filters > 16) {
        fprintf(stderr, "can_sock: bad interface name or filter count\n");
        return -EINVAL;
    }
    snprintf(s->ifname, sizeof s->ifname, "%s", ifname);
    s->bus_state = CAN_SOCK_BUS_ACTIVE;
    int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) {
        return fail(s, "socket(PF_CAN)");
    }
    s->fd = fd;
    int rc;
    if (n_filters > 0) {
        struct can_filter kf[16];
        for (int i = 0; i < n_filters; i++) {
            kf[i].can_id = filters[i].id;
            kf[i].can_mask = filters[i].mask | CAN_EFF_FLAG | CAN_RTR_FLAG; /* base data only */
        }
        rc = setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, kf,
                        (socklen_t)((size_t)n_filters * sizeof kf[0]));
        if (rc < 0) {
            rc = fail(s, "setsockopt(CAN_RAW_FILTER)");
            goto out;
        }
    }
    if (err_frames) {
        can_err_mask_t m = CAN_ERR_MASK;
        if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &m, sizeof m) < 0) {
            rc = fail(s, "setsockopt(CAN_RAW_ERR_FILTER)");
            goto out;
        }
    }
    int one = 1;
    if (setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) < 0) {
        rc = fail(s, "setsockopt(SO_RXQ_OVFL)");
        goto out;
    }
    if (setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &one, sizeof one) < 0) {
        rc = fail(s, "setsockopt(SO_TIMESTAMP)");
        goto out;
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", ifname);
    if (ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
        rc = fail(s, "ioctl(SIOCGIFINDEX)");
        goto out;
    }
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) < 0) {
        rc = fail(s, "bind");
        goto out;
    }
    return 0;
out:
    close(fd);
    s->fd = -1;
    return rc;
}

void can_sock_close(can_sock_t *s)
{
    if (s->fd >= 0) {
        close(s->fd);
    }
    s->fd = -1;
}

int can_sock_send(can_sock_t *s, const canbus_frame_t *f)
{
    struct can_frame cf;
    memset(&cf, 0, sizeof cf);
    cf.can_id = f->id & ((f->flags & CANBUS_F_EXT) ? CAN_EFF_MASK : CAN_SFF_MASK);
    if (f->flags & CANBUS_F_EXT) {
        cf.can_id |= CAN_EFF_FLAG;
    }
    if (f->flags & CANBUS_F_RTR) {
        cf.can_id |= CAN_RTR_FLAG;
    }
    cf.len = f->len > 8 ? 8 : f->len;
    memcpy(cf.data, f->data, cf.len);
    ssize_t n = write(s->fd, &cf, sizeof cf);
    if (n != (ssize_t)sizeof cf) {
        int e = n < 0 ? errno : EIO;
        s->cnt.tx_errors++;
        if (e == ENETDOWN || e == ENXIO || e == ENODEV) {
            s->bus_state = CAN_SOCK_BUS_DOWN;
        }
        return -e;
    }
    s->cnt.tx_frames++;
    s->cnt.tx_bits += canbus_frame_bits_exact(f);
    return 0;
}

int can_sock_recv(can_sock_t *s, canbus_frame_t *f, int64_t *t_us)
{
    struct can_frame cf;
    struct iovec iov = {.iov_base = &cf, .iov_len = sizeof cf};
    char ctrl[CMSG_SPACE(sizeof(struct timeval)) + CMSG_SPACE(sizeof(uint32_t))];
    struct msghdr msg;
    memset(&msg, 0, sizeof msg);
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = ctrl;
    msg.msg_controllen = sizeof ctrl;
    ssize_t n = recvmsg(s->fd, &msg, 0);
    if (n < 0) {
        if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) {
            return 0;
        }
        int e = errno;
        if (e == ENETDOWN || e == ENXIO || e == ENODEV) {
            s->bus_state = CAN_SOCK_BUS_DOWN;
        }
        return -e;
    }
    if ((size_t)n != sizeof cf) {
        return -EIO; /* CAN FD frame on a classic socket cannot happen; say so if it does */
    }
    *t_us = 0;
    for (struct cmsghdr *c = CMSG_FIRSTHDR(&msg); c != NULL; c = CMSG_NXTHDR(&msg, c)) {
        if (c->cmsg_level != SOL_SOCKET) {
            continue;
        }
        if (c->cmsg_type == SO_TIMESTAMP) {
            struct timeval tv;
            memcpy(&tv, CMSG_DATA(c), sizeof tv);
            *t_us = (int64_t)tv.tv_sec * 1000000 + tv.tv_usec;
        } else if (c->cmsg_type == SO_RXQ_OVFL) {
            uint32_t drops;
            memcpy(&drops, CMSG_DATA(c), sizeof drops);
            /* Cumulative per socket: add the difference (wraps like the kernel's u32). */
            s->cnt.rx_overflow += (uint32_t)(drops - s->kernel_drops);
            s->kernel_drops = drops;
        }
    }
    memset(f, 0, sizeof *f);
    f->len = cf.len > 8 ? 8 : cf.len;
    memcpy(f->data, cf.data, f->len);
    if (cf.can_id & CAN_ERR_FLAG) {
        f->flags = CANBUS_F_ERR;
        f->id = cf.can_id & CAN_ERR_MASK;
        s->cnt.error_frames++;
        bool ovf = false;
        s->bus_state = can_sock_error_state(f, s->bus_state, &ovf);
        if (ovf) {
            s->cnt.ctrl_overflow++;
        }
        return 1;
    }
    if (cf.can_id & CAN_EFF_FLAG) {
        f->flags |= CANBUS_F_EXT;
        f->id = cf.can_id & CAN_EFF_MASK;
    } else {
        f->id = cf.can_id & CAN_SFF_MASK;
    }
    if (cf.can_id & CAN_RTR_FLAG) {
        f->flags |= CANBUS_F_RTR;
    }
    s->cnt.rx_frames++;
    s->cnt.rx_bits += canbus_frame_bits_exact(f);
    return 1;
}

int can_sock_take_error(can_sock_t *s)
{
    int err = 0;
    socklen_t len = sizeof err;
    if (getsockopt(s->fd, SOL_SOCKET, SO_ERROR, &err, &len) < 0) {
        return fail(s, "getsockopt(SO_ERROR)");
    }
    if (err == ENETDOWN || err == ENXIO || err == ENODEV) {
        s->bus_state = CAN_SOCK_BUS_DOWN;
    }
    return -err;
}

int can_sock_error_state(const canbus_frame_t *f, int prev_state, bool *ctrl_overflow)
{
    *ctrl_overflow = false;
    if (!(f->flags & CANBUS_F_ERR)) {
        return prev_state;
    }
    if (f->id & CAN_ERR_BUSOFF) {
        return CAN_SOCK_BUS_OFF;
    }
    int st = prev_state;
    if (f->id & CAN_ERR_RESTARTED) {
        st = CAN_SOCK_BUS_ACTIVE;
    }
    if ((f->id & CAN_ERR_CRTL) && f->len >= 2) {
        uint8_t c = f->data[1];
        if (c & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) {
            *ctrl_overflow = true;
        }
        if (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) {
            st = CAN_SOCK_BUS_PASSIVE;
        } else if (c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) {
            st = CAN_SOCK_BUS_WARNING;
        } else if (c & CAN_ERR_CRTL_ACTIVE) {
            st = CAN_SOCK_BUS_ACTIVE;
        }
    }
    return st;
}

const char *can_sock_bus_state_name(int bus_state)
{
    switch (bus_state) {
    case CAN_SOCK_BUS_ACTIVE: return "active";
    case CAN_SOCK_BUS_WARNING: return "warning";
    case CAN_SOCK_BUS_PASSIVE: return "passive";
    case CAN_SOCK_BUS_OFF: return "bus-off";
    case CAN_SOCK_BUS_DOWN: return "down";
    default: return "?";
    }
}

int64_t can_sock_now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

/* A native 1 kHz UDP client for benchmarks/server.py (issue 19): the server's latency without a Python client.
 *
 * Usage:  _udp_client MODE SECONDS      MODE: "server" (answers are set-point datagrams, matched by their
 *                                        in_seq, state running) or "echo" (answers are the cue datagram itself,
 *                                        matched by its seq).
 *         _udp_client reflect           a native echo: binds 127.0.0.1:0, prints the port, sends every datagram
 *                                        back to its sender until one that is "stop" (the loopback floor).
 * It binds 127.0.0.1:0, prints that port on stdout, reads "PORT\n" (where to send) from stdin, then sends a cue
 * datagram (docs/cueing.md: INPUT_HEADER "<4sBBHQd" + 6 little-endian f64) every millisecond for SECONDS,
 * waiting in ppoll() between sends (no busy loop), and prints one line: the sent count, then every matched
 * latency in microseconds (CLOCK_MONOTONIC before sendto → after recv of the answer).
 * Little-endian hosts only (x86-64, aarch64), as the datagram format.
 */
#define _GNU_SOURCE
#include <arpa/inet.h>
#include <math.h>
#include <poll.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>

static double mono(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }
static double wall(void) { struct timespec t; clock_gettime(CLOCK_REALTIME, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }

int main(int argc, char **argv) {
    if (argc == 2 && strcmp(argv[1], "reflect") == 0) {
        int r = socket(AF_INET, SOCK_DGRAM, 0);
        struct sockaddr_in a = {0};
        a.sin_family = AF_INET; a.sin_addr.s_addr = htonl(INADDR_LOOPBACK); a.sin_port = 0;
        if (bind(r, (struct sockaddr *)&a, sizeof a) != 0) { perror("bind"); return 1; }
        socklen_t al = sizeof a;
        getsockname(r, (struct sockaddr *)&a, &al);
        printf("%d\n", ntohs(a.sin_port)); fflush(stdout);
        unsigned char buf[65536];
        for (;;) {
            struct sockaddr_in from; socklen_t fl = sizeof from;
            ssize_t n = recvfrom(r, buf, sizeof buf, 0, (struct sockaddr *)&from, &fl);
            if (n == 4 && memcmp(buf, "stop", 4) == 0) return 0;
            if (n > 0) sendto(r, buf, (size_t)n, 0, (struct sockaddr *)&from, fl);
        }
    }
    if (argc != 3) { fprintf(stderr, "usage: _udp_client server|echo SECONDS  or  _udp_client reflect\n"); return 2; }
    int echo = strcmp(argv[1], "echo") == 0;
    double seconds = atof(argv[2]);
    int s = socket(AF_INET, SOCK_DGRAM, 0);
    struct sockaddr_in me = {0}, dst = {0};
    me.sin_family = AF_INET; me.sin_addr.s_addr = htonl(INADDR_LOOPBACK); me.sin_port = 0;
    if (bind(s, (struct sockaddr *)&me, sizeof me) != 0) { perror("bind"); return 1; }
    socklen_t ml = sizeof me;
    getsockname(s, (struct sockaddr *)&me, &ml);
    printf("%d\n", ntohs(me.sin_port)); fflush(stdout);
    int port = 0;
    if (scanf("%d", &port) != 1) return 1;
    dst.sin_family = AF_INET; dst.sin_addr.s_addr = htonl(INADDR_LOOPBACK); dst.sin_port = htons((uint16_t)port);
    size_t cap = (size_t)(seconds * 1000.0) + 16;
    double *sent_at = calloc(cap + 1, sizeof(double)), *lat = malloc(cap * sizeof(double));
    size_t nlat = 0; uint64_t seq = 0;
    unsigned char out[24 + 48], in[65536];
    double t0 = mono(), next = t0;
    for (;;) {
        double now = mono();
        if (now - t0 >= seconds) break;
        if (now >= next && seq < cap) {
            next += 1e-3;
            double tt = now - t0, v[6] = {2.0 * sin(3.0 * tt), sin(2.0 * tt), 9.80665, 0.0, 0.0, 0.3 * sin(tt)};
            double tw = wall();
            seq++;
            memcpy(out, "PRCU", 4); out[4] = 1; out[5] = 1; out[6] = 6; out[7] = 0;
            memcpy(out + 8, &seq, 8); memcpy(out + 16, &tw, 8); memcpy(out + 24, v, 48);
            sent_at[seq] = mono();
            sendto(s, out, sizeof out, 0, (struct sockaddr *)&dst, sizeof dst);
        }
        double wait = next - mono();
        struct pollfd p = {s, POLLIN, 0};
        if (wait < 0) wait = 0;
        struct timespec to = {(time_t)wait, (long)((wait - (double)(time_t)wait) * 1e9)};
        if (ppoll(&p, 1, &to, NULL) > 0) {
            for (;;) {
                ssize_t n = recv(s, in, sizeof in, MSG_DONTWAIT);
                if (n <= 0) break;
                double ta = mono();
                uint64_t k = 0;
                if (echo) { if (n >= 16) memcpy(&k, in + 8, 8); }
                else if (n >= 32 && memcmp(in, "PRSP", 4) == 0 && in[5] == 0) memcpy(&k, in + 24, 8);
                if (k >= 1 && k <= seq && sent_at[k] > 0.0 && nlat < cap) { lat[nlat++] = (ta - sent_at[k]) * 1e6; sent_at[k] = 0.0; }
            }
        }
    }
    printf("%llu", (unsigned long long)seq);
    for (size_t i = 0; i < nlat; i++) printf(" %.3f", lat[i]);
    printf("\n");
    return 0;
}

/* Built with -O2 -D_FORTIFY_SOURCE=2 and non-constant open flags, so glibc routes open() to
 * __open_2 and openat() to __openat_2 (hardware.md §5.1): the preload library must catch those.
 * Known answer on paper-platform.toml: select 0x70 channel 1 with write(), read the control byte back
 * with read() (0x02), then read "H43" from the chip through a second descriptor opened with openat()
 * on /dev/i2c/1 — the selection made through the first descriptor is seen through the second. */
#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <stdio.h>
#include <sys/ioctl.h>
#include <unistd.h>

int main(int argc, char** argv) {
    (void)argv;
    const int flags = argc > 99 ? O_RDONLY : O_RDWR | O_CLOEXEC;   /* not a compile-time constant */
    int a = open("/dev/i2c-1", flags);
    if (a < 0) { perror("open /dev/i2c-1"); return 1; }
    if (ioctl(a, I2C_SLAVE, 0x70) < 0) { perror("I2C_SLAVE 0x70"); return 2; }
    unsigned char sel = 0x02, back = 0;
    if (write(a, &sel, 1) != 1) { perror("write"); return 3; }
    if (read(a, &back, 1) != 1 || back != 0x02) { fprintf(stderr, "mux read back 0x%02x\n", back); return 4; }
    int b = openat(AT_FDCWD, "/dev/i2c/1", flags);
    if (b < 0) { perror("openat /dev/i2c/1"); return 5; }
    if (ioctl(b, I2C_SLAVE, 0x1e) < 0) { perror("I2C_SLAVE 0x1e"); return 6; }
    unsigned char reg = 0x0a, id[3] = {0};
    if (write(b, &reg, 1) != 1 || read(b, id, 3) != 3) { perror("chip"); return 7; }
    if (id[0] != 'H' || id[1] != '4' || id[2] != '3') { fprintf(stderr, "id %02x %02x %02x\n", id[0], id[1], id[2]); return 8; }
    if (close(a) != 0 || close(b) != 0) { perror("close"); return 9; }
    if (ioctl(a, I2C_SLAVE, 0x1e) == 0) { fprintf(stderr, "closed descriptor still emulated\n"); return 10; }
    printf("H43 via __open_2/__openat_2, read(), write()\n");
    return 0;
}

/*
 * jdeclient.c - a JDE-era client of otos and oculo, written the way the 2002-2006 clients
 * were: plain BSD sockets, a 20-byte name, one ASCII line per message cut at '\n' and read
 * with sscanf, motor commands resent every 100 ms, and one image asked for with 1017.
 *
 * It subscribes to sonar and encoders, drives a square (four 400 mm sides, four 90 degree
 * left turns; w is counter-clockwise positive), asks oculo for one 320x240 frame and writes it
 * as a PPM (the wire is B,G,R; PPM is R,G,B), then says goodbye to both servers.
 *
 *   cc -O2 -o jdeclient jdeclient.c
 *   ./jdeclient HOST OTOS_PORT OCULO_PORT image.ppm
 */
#include <arpa/inet.h>
#include <errno.h>
#include <math.h>
#include <netdb.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#define MAX_MESSAGE 2048
#define MAX_CLIENT_NAME 20
#define SIDE_MM 400.0
#define SPEED_MM_S 200.0
#define TURN_DEG_S 30.0
#define TIME_LIMIT_S 60.0

static float us[16];
static unsigned long us_clock[16];
static float robot_x, robot_y, robot_theta; /* mm, mm, degrees */
static unsigned long encoders_clock;
static int sonar_messages, encoder_messages;

static double now_s(void)
{
  struct timeval tv;
  gettimeofday(&tv, NULL);
  return tv.tv_sec + tv.tv_usec / 1e6;
}

static int connect_server(const char *host, const char *port, const char *name)
{
  struct addrinfo hints, *res;
  char field[MAX_CLIENT_NAME];
  int fd;

  memset(&hints, 0, sizeof(hints));
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_STREAM;
  if (getaddrinfo(host, port, &hints, &res) != 0) {
    fprintf(stderr, "jdeclient: cannot resolve %s\n", host);
    return -1;
  }
  fd = socket(res->ai_family, res->ai_socktype, res->ai_protocol);
  if (fd < 0 || connect(fd, res->ai_addr, res->ai_addrlen) < 0) {
    fprintf(stderr, "jdeclient: cannot connect to %s:%s: %s\n", host, port, strerror(errno));
    freeaddrinfo(res);
    return -1;
  }
  freeaddrinfo(res);
  /* The server always reads a name first: 20 bytes, NUL padded. */
  memset(field, 0, sizeof(field));
  strncpy(field, name, sizeof(field));
  write(fd, field, sizeof(field));
  return fd;
}

static void send_line(int fd, const char *line)
{
  write(fd, line, strlen(line));
}

static void serve_otos_message(char *line)
{
  int code, n, i;
  unsigned long tag;
  float reading, x, y, theta;
  unsigned long t;
  char *p;

  if (sscanf(line, "%d %lu%n", &code, &tag, &n) < 2)
    return;
  if (code == 1) {
    sonar_messages++;
    p = line + n;
    while (sscanf(p, "%d %f%n", &i, &reading, &n) == 2) {
      if (i >= 0 && i < 16) {
        us[i] = reading;
        us_clock[i] = tag;
      }
      p += n;
    }
  } else if (code == 10) {
    if (sscanf(line, "%d %lu %f %f %f %lu", &code, &tag, &x, &y, &theta, &t) == 6) {
      robot_x = x;
      robot_y = y;
      robot_theta = theta;
      encoders_clock = tag;
      encoder_messages++;
    }
  }
}

/* Reads what otos sent within timeout_ms and serves every complete line. */
static int read_otos(int fd, char *buf, int *len, int timeout_ms)
{
  fd_set set;
  struct timeval tv;
  int r;
  char *nl;

  FD_ZERO(&set);
  FD_SET(fd, &set);
  tv.tv_sec = 0;
  tv.tv_usec = timeout_ms * 1000;
  if (select(fd + 1, &set, NULL, NULL, &tv) <= 0)
    return 0;
  r = read(fd, buf + *len, MAX_MESSAGE - *len);
  if (r <= 0)
    return -1;
  *len += r;
  while ((nl = memchr(buf, '\n', *len)) != NULL) {
    *nl = '\0';
    serve_otos_message(buf);
    *len -= (nl + 1 - buf);
    memmove(buf, nl + 1, *len);
  }
  if (*len == MAX_MESSAGE) /* a line too long: throw it away, as JDE does */
    *len = 0;
  return 0;
}

static double angle_diff(double a, double b)
{
  double d = fmod(a - b, 360.0);
  if (d > 180.0)
    d -= 360.0;
  if (d <= -180.0)
    d += 360.0;
  return d;
}

static int drive_square(int otos)
{
  char buf[MAX_MESSAGE + 1], cmd[64];
  int len = 0, side = 0, turning = 0;
  double start = now_s(), last_cmd = 0.0;
  float x0, y0, th0;
  float v, w;

  while (encoder_messages == 0 && now_s() - start < 5.0)
    if (read_otos(otos, buf, &len, 100) < 0)
      return -1;
  if (encoder_messages == 0) {
    fprintf(stderr, "jdeclient: no encoders\n");
    return -1;
  }
  x0 = robot_x;
  y0 = robot_y;
  th0 = robot_theta;
  while (side < 4 && now_s() - start < TIME_LIMIT_S) {
    if (!turning && hypot(robot_x - x0, robot_y - y0) >= SIDE_MM) {
      turning = 1;
      th0 = robot_theta;
    } else if (turning && angle_diff(robot_theta, th0) >= 90.0 - 2.0) {
      turning = 0;
      side++;
      x0 = robot_x;
      y0 = robot_y;
    }
    v = turning ? 0.0 : SPEED_MM_S;
    w = turning ? TURN_DEG_S : 0.0;
    if (now_s() - last_cmd >= 0.1) {
      snprintf(cmd, sizeof(cmd), "22 %1.1f 0.0\n23 %1.1f 0.0\n", v, w);
      send_line(otos, cmd);
      last_cmd = now_s();
    }
    if (read_otos(otos, buf, &len, 20) < 0)
      return -1;
  }
  send_line(otos, "22 0.0 0.0\n23 0.0 0.0\n");
  return side;
}

static int grab_image(int oculo, const char *path)
{
  char line[MAX_MESSAGE + 1];
  int len = 0, code, device, columns, rows, bpp, r, i;
  unsigned long tag;
  unsigned char *image;
  long size, got = 0;
  char *nl = NULL;
  FILE *f;

  send_line(oculo, "1017 0\n");
  while (nl == NULL) {
    r = read(oculo, line + len, 1);  /* the header byte by byte; the image follows it */
    if (r <= 0)
      return -1;
    len += r;
    if (line[len - 1] == '\n')
      nl = line + len - 1;
    if (len == MAX_MESSAGE)
      return -1;
  }
  *nl = '\0';
  if (sscanf(line, "%d %lu %d %d %d %d", &code, &tag, &device, &columns, &rows, &bpp) != 6 ||
      code != 1018 || bpp != 3)
    return -1;
  size = (long)columns * rows * bpp;
  image = malloc(size);
  if (image == NULL)
    return -1;
  while (got < size) {
    r = read(oculo, image + got, size - got);
    if (r <= 0) {
      free(image);
      return -1;
    }
    got += r;
  }
  f = fopen(path, "wb");
  if (f == NULL) {
    free(image);
    return -1;
  }
  fprintf(f, "P6\n%d %d\n255\n", columns, rows);
  for (i = 0; i < columns * rows; i++) {
    fputc(image[3 * i + 2], f);  /* R */
    fputc(image[3 * i + 1], f);  /* G */
    fputc(image[3 * i], f);      /* B */
  }
  fclose(f);
  free(image);
  printf("image: %dx%d tag %lu -> %s\n", columns, rows, tag, path);
  return 0;
}

int main(int argc, char **argv)
{
  int otos, oculo, sides;

  if (argc != 5) {
    fprintf(stderr, "usage: %s HOST OTOS_PORT OCULO_PORT IMAGE.ppm\n", argv[0]);
    return 2;
  }
  otos = connect_server(argv[1], argv[2], "legacyjde");
  if (otos < 0)
    return 1;
  send_line(otos, "2\n");  /* subscribe_us */
  send_line(otos, "11\n"); /* subscribe_encoders */
  sides = drive_square(otos);
  printf("square: %d sides, sonar messages %d, encoder messages %d\n", sides, sonar_messages,
         encoder_messages);
  printf("encoders: %1.1f %1.1f %1.5f\n", robot_x, robot_y, robot_theta);
  printf("sonar 0: %1.1f mm (tag %lu)\n", us[0], us_clock[0]);
  send_line(otos, "0\n");
  close(otos);

  oculo = connect_server(argv[1], argv[3], "legacyjde");
  if (oculo < 0)
    return 1;
  if (grab_image(oculo, argv[4]) < 0) {
    fprintf(stderr, "jdeclient: no image\n");
    return 1;
  }
  send_line(oculo, "1000\n");
  close(oculo);
  return sides == 4 ? 0 : 1;
}

/* example.c -- evaluate the forward kinematics of baxter_left at a given q.
 * Build: make   (or: cmake -S . -B build && cmake --build build)
 * Usage: ./sdq_baxter_left_example q1 ... q7     (7 joint positions, rad or m)
 * Prints the end-effector pose DQ [r: w x y z | d: w x y z], d = 1/2 t r (t in m).
 */
#include <stdio.h>
#include <stdlib.h>
#include "sdq_baxter_left.h"

int main(int argc, char** argv) {
  double q[7], x[8];
  int i, status;
  if (argc != 8) {
    fprintf(stderr, "usage: %s q1 ... q7  (7 joint positions)\n", argv[0]);
    return 2;
  }
  for (i = 0; i < 7; ++i) {
    char* end;
    q[i] = strtod(argv[i + 1], &end);
    if (end == argv[i + 1] || *end != '\0') {
      fprintf(stderr, "not a number: %s\n", argv[i + 1]);
      return 2;
    }
  }
  status = sdq_baxter_left_fk_eval(q, x);
  if (status != 0) {
    fprintf(stderr, "sdq_baxter_left_fk_eval failed with status %d\n", status);
    return 1;
  }
  printf("x = [%.17g %.17g %.17g %.17g | %.17g %.17g %.17g %.17g]\n",
         x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7]);
  return 0;
}

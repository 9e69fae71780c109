/* example.c -- evaluate the forward kinematics of test_chain at a given q.
 * Build: make   (or: cmake -S . -B build && cmake --build build)
 * Usage: ./sdq_test_chain_example q1 ... q4     (4 joint positions, rad or m)
 * Prints the end-effector pose DQ [r: w x y z | d: w x y z], d = 1/2 t r (t in m).
 */
#include <stdio.h>
#include <stdlib.h>
#include "sdq_test_chain.h"

int main(int argc, char** argv) {
  double q[4], x[8];
  int i, status;
  if (argc != 5) {
    fprintf(stderr, "usage: %s q1 ... q4  (4 joint positions)\n", argv[0]);
    return 2;
  }
  for (i = 0; i < 4; ++i) {
    char* end;
    q[i] = strtod(argv[i + 1], &end);
    if (end == argv[i + 1] || *end != '\0') {
      fprintf(stderr, "not a number: %s\n", argv[i + 1]);
      return 2;
    }
  }
  status = sdq_test_chain_fk_eval(q, x);
  if (status != 0) {
    fprintf(stderr, "sdq_test_chain_fk_eval failed with status %d\n", status);
    return 1;
  }
  printf("x = [%.17g %.17g %.17g %.17g | %.17g %.17g %.17g %.17g]\n",
         x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7]);
  return 0;
}

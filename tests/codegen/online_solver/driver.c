/* Solves the hand-written QP of qp.h at each argument triple t1 t2 c: prints "status iterations z1 z2"
   per triple (z stays 99 where the solver leaves it untouched). */
#include <stdio.h>
#include <stdlib.h>

#include "qp.h"
#include "online_solver.c"

int main(int argc, char** argv) {
  int k;
  for (k = 1; k + 2 < argc; k += 3) {
    const empc_real param[EMPC_N_PARAMETER] = {(empc_real)strtod(argv[k], NULL), (empc_real)strtod(argv[k + 1], NULL),
                                               (empc_real)strtod(argv[k + 2], NULL)};
    empc_real u[EMPC_N_OUTPUT] = {(empc_real)99, (empc_real)99}, v[EMPC_N_OUTPUT] = {(empc_real)99, (empc_real)99};
    empc_workspace work;
    int iterations = -1;
    const int status = empc_solve(param, u, &work, &iterations);
    /* The static-workspace entry gives the same answer. */
    if (empc_evaluate(param, v) != status || u[0] != v[0] || u[1] != v[1]) return 3;
    printf("%d %d %.17g %.17g\n", status, iterations, (double)u[0], (double)u[1]);
  }
  return 0;
}

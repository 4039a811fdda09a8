/* Evaluates the hand-written law of tables.h at each argument: prints "status region u" per line. */
#include <stdio.h>
#include <stdlib.h>

#include "tables.h"
#include "evaluator.c"

int main(int argc, char** argv) {
  int k;
  for (k = 1; k < argc; ++k) {
    const empc_real param[EMPC_N_PARAMETER] = {(empc_real)strtod(argv[k], NULL)};
    empc_real u[EMPC_N_OUTPUT] = {(empc_real)99};
    const int status = empc_evaluate(param, u);
    printf("%d %ld %.17g\n", status, empc_locate(param), (double)u[0]);
  }
  return 0;
}

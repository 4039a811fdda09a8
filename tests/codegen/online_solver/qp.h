/* The header and tables of a small QP, written by hand for the online solver
   (src/codegen/c/online_solver.c) as the generator would write them (tests/codegen/online_solver_test.cpp):
     min 1/2 |z|^2 - (t1 z1 + t2 z2)   s.t.  -1 <= z1, z2 <= 1,   z1 + z2 <= c,   -z1 - z2 <= 1.5,
   param = [t1, t2, c]: z is the projection of (t1, t2) onto the box cut by the two diagonal rows;
   infeasible for c < -1.5. With EMPC_ZERO_ROWS also the row 0'z <= 3 + c (infeasible for c < -3 at
   once). H = I, so R = R^{-1} = I, M = A / |A|, v = f = -(t1, t2) and d = b / |A| + M v. */
#ifdef TEST_FLOAT
typedef float empc_real;
#else
typedef double empc_real;
#endif

#define EMPC_N_PARAMETER 3
#define EMPC_N_OUTPUT 2
#define EMPC_N_VARIABLE 2
#define EMPC_N_CONSTRAINT 6
#define EMPC_N_ZERO_ROWS 1
#define EMPC_CAPACITY (EMPC_N_VARIABLE + 1)
#ifndef EMPC_MAX_ITERATIONS
#define EMPC_MAX_ITERATIONS 100
#endif
/* The generator's tolerances (codegen::online_tolerances). */
#ifdef TEST_FLOAT
#define EMPC_PRIMAL_TOLERANCE 1e-5
#define EMPC_DUAL_TOLERANCE 1e-6
#define EMPC_PIVOT_TOLERANCE 1e-4
#define EMPC_ACCURACY 1e-3
#else
#define EMPC_PRIMAL_TOLERANCE 1e-10
#define EMPC_DUAL_TOLERANCE 1e-14
#define EMPC_PIVOT_TOLERANCE 1e-10
#define EMPC_ACCURACY 1e-8
#endif
#define EMPC_FOUND 0
#define EMPC_INFEASIBLE 1
#define EMPC_ITERATION_LIMIT 2
#define EMPC_NUMERICAL_ERROR 3
#define EMPC_NOT_FINITE 4

typedef struct {
  empc_real d[EMPC_N_CONSTRAINT];
  empc_real u[EMPC_N_VARIABLE];
  empc_real lam[EMPC_CAPACITY], lam_star[EMPC_CAPACITY];
  empc_real p[EMPC_CAPACITY], work[EMPC_CAPACITY];
  empc_real D[EMPC_CAPACITY];
  empc_real L[EMPC_CAPACITY][EMPC_CAPACITY];
  int working[EMPC_CAPACITY];
  int n_working;
  unsigned char in_working[EMPC_N_CONSTRAINT];
} empc_workspace;

int empc_evaluate(const empc_real param[EMPC_N_PARAMETER], empc_real u[EMPC_N_OUTPUT]);
int empc_solve(const empc_real param[EMPC_N_PARAMETER], empc_real u[EMPC_N_OUTPUT], empc_workspace* work,
               int* iterations);

#define S 0.70710678118654752440
/* Rows z1 <= 1, -z1 <= 1, z2 <= 1, -z2 <= 1, (z1 + z2) / sqrt 2 <= c / sqrt 2,
   -(z1 + z2) / sqrt 2 <= 1.5 / sqrt 2. */
static const empc_real empc_M[EMPC_N_CONSTRAINT][EMPC_N_VARIABLE] = {{1.0, 0.0},  {-1.0, 0.0}, {0.0, 1.0},
                                                                     {0.0, -1.0}, {S, S},      {-S, -S}};
static const empc_real empc_d[EMPC_N_CONSTRAINT][EMPC_N_PARAMETER + 1] = {{-1.0, 0.0, 0.0, 1.0}, {1.0, 0.0, 0.0, 1.0},
                                                                          {0.0, -1.0, 0.0, 1.0}, {0.0, 1.0, 0.0, 1.0},
                                                                          {-S, -S, S, 0.0},      {S, S, 0.0, 1.5 * S}};
/* z = R^{-1} (u - v) = u + (t1, t2). */
static const empc_real empc_out_u[EMPC_N_OUTPUT][EMPC_N_VARIABLE] = {{1.0, 0.0}, {0.0, 1.0}};
static const empc_real empc_out_p[EMPC_N_OUTPUT][EMPC_N_PARAMETER + 1] = {{-1.0, 0.0, 0.0, 0.0}, {0.0, -1.0, 0.0, 0.0}};
#if EMPC_ZERO_ROWS
static const empc_real empc_zero_row_b[EMPC_N_ZERO_ROWS][EMPC_N_PARAMETER + 1] = {{0.0, 0.0, 1.0, 3.0}};
#endif

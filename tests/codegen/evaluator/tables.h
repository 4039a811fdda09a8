/* The tables of a small law, written by hand for the evaluator (src/codegen/c/evaluator.c) as the
   generator would write them, with the feature macros given by -D (tests/codegen/evaluator_test.cpp).
   One parameter x, one output: u = -1 on [-2, -1], x on [-1, 1] (with EMPC_LATTICE the max-min
   max(min(x, 0.5), -0.5)), 1 on [1, 2]; mirror x (EMPC_MIRRORED), clamp to [-0.75, 0.75]
   (EMPC_CLAMP), limits 0.25 x - 0.3 <= u <= 0.25 x + 0.3 (EMPC_LIMITS). */
#include <stdint.h>

#ifdef TEST_FLOAT
typedef float empc_real;
#else
typedef double empc_real;
#endif

#define EMPC_N_PARAMETER 1
#define EMPC_N_OUTPUT 1
#define EMPC_N_REGIONS 3
#define EMPC_FOUND 0
#define EMPC_OUTSIDE 1
#define EMPC_TOLERANCE ((empc_real)1e-6)

long empc_locate(const empc_real param[EMPC_N_PARAMETER]);
int empc_evaluate(const empc_real param[EMPC_N_PARAMETER], empc_real u[EMPC_N_OUTPUT]);

/* h0: x <= -1, h1: x <= 1, h2: x <= 2, h3: x <= -2; code 2 h + negated. */
static const empc_real empc_hyperplane[4][EMPC_N_PARAMETER + 1] = {{1.0, -1.0}, {1.0, 1.0}, {1.0, 2.0}, {1.0, -2.0}};
static const uint8_t empc_region_start[4] = {0, 2, 4, 6};
static const uint16_t empc_region_rows[6] = {0, 7, 1, 2, 3, 4};

#if EMPC_LATTICE
#define EMPC_MAX_LATTICE_LAWS 3
static const empc_real empc_law[5][EMPC_N_OUTPUT][EMPC_N_PARAMETER + 1] = {
    {{0.0, -1.0}}, {{1.0, 0.0}}, {{0.0, 1.0}}, {{0.0, 0.5}}, {{0.0, -0.5}}};
static const uint8_t empc_region_law[4] = {0, 1, 4, 5};
static const uint8_t empc_law_list[5] = {0, 1, 3, 4, 2};
static const uint8_t empc_region_term[4] = {0, 0, 2, 2};
static const uint8_t empc_term_mask[2] = {3, 4};
#else
static const empc_real empc_law[3][EMPC_N_OUTPUT][EMPC_N_PARAMETER + 1] = {{{0.0, -1.0}}, {{1.0, 0.0}}, {{0.0, 1.0}}};
static const uint8_t empc_region_law[3] = {0, 1, 2};
#endif

#if EMPC_TREE
/* node 0: x <= -1 ? region 0 : node 1;  node 1: x <= 1 ? (region 1 | leaf {0, 1}) : region 2. */
#define EMPC_N_NODES 2
#define EMPC_TREE_DEPTH 2
static const uint8_t empc_node_test[2] = {0, 2};
static const uint8_t empc_node_true[2] = {2, 3};
static const uint8_t empc_node_false[2] = {1, 4};
#if !EMPC_DIRECT
/* leaf 0: {0}, leaf 1: {0, 1}, leaf 2: {2} */
static const uint8_t empc_leaf_start[4] = {0, 1, 3, 4};
static const uint8_t empc_leaf_regions[4] = {0, 0, 1, 2};
#endif
#else
/* No node: leaf 1 lists every region (leaf 0 is empty). */
#define EMPC_N_NODES 0
#define EMPC_TREE_DEPTH 0
#define EMPC_ROOT_LEAF 1
static const uint8_t empc_leaf_start[3] = {0, 0, 3};
static const uint8_t empc_leaf_regions[3] = {2, 0, 1};
#endif

#if EMPC_MIRRORED
static const empc_real empc_mirror[EMPC_N_PARAMETER] = {1.0};
#endif

#if EMPC_CLAMP
static const empc_real empc_out_min[EMPC_N_OUTPUT] = {-0.75};
static const empc_real empc_out_max[EMPC_N_OUTPUT] = {0.75};
#endif

#if EMPC_LIMITS
#define EMPC_N_LIMITS 2
static const empc_real empc_limit[2][EMPC_N_PARAMETER + 1] = {{0.25, 0.3}, {0.25, -0.3}};
static const uint8_t empc_limit_output[2] = {0, 0};
static const uint8_t empc_limit_upper[2] = {1, 0};
#endif

/*
 * Standalone tests of the height maps (rf_heightmap): make -C csrc test
 * Prints one line per failed check and a closing "N passed, N failed" line.
 */
#include <math.h>
#include <stdio.h>

#include "../rf_heightmap.h"
#include "../rf_status.h"

#include "check.h"


/* a ball-only head (no cone): r1 = 0.5, whole ball */
static const rf_head_solid BALL = {0.5, -1.0, 0.0, -1.0, 0.0};
/* a cylinder-like head: hemisphere r = 0.4 and a cylinder of radius 0.4, length 0.6 */
static const rf_head_solid CYL = {0.4, -0.4, 0.4, -1.0, 0.4};

static void test_ball(void)
{
    /* axis along +Y, O4 at (0, 1, 2): ball centre (0, 0.5, 2) */
    const double o[3] = {0.0, 1.0, 2.0}, ax[3] = {0.0, 1.0, 0.0};
    double x[5] = {-0.6, -0.3, 0.0, 0.3, 0.6}, y[3] = {0.2, 0.5, 0.8};
    double h[15];
    unsigned char cov[15];
    long owner[15];
    int st = rf_heightmap(&BALL, 1, o, ax, 2, 1, 5, x, 3, y, -7.0, h, cov, owner, NULL);
    CHECK(st == RF_OK, "status %d", st);
    for (int j = 0; j < 3; j++) {
        for (int i = 0; i < 5; i++) {
            double d2 = x[i] * x[i] + (y[j] - 0.5) * (y[j] - 0.5);
            int in = d2 <= 0.25;
            CHECK(cov[j * 5 + i] == in, "coverage at (%d, %d)", i, j);
            if (in)
                CHECK(fabs(h[j * 5 + i] - (2.0 + sqrt(0.25 - d2))) < 1e-14, "top at (%d, %d)", i, j);
            else
                CHECK(h[j * 5 + i] == -7.0 && owner[j * 5 + i] == -1, "fill at (%d, %d)", i, j);
        }
    }
    /* the floor (min Z) mirrors the roof */
    st = rf_heightmap(&BALL, 1, o, ax, 2, -1, 5, x, 3, y, 0.0, h, cov, NULL, NULL);
    CHECK(st == RF_OK && fabs(h[1 * 5 + 2] - 1.5) < 1e-14, "floor %g", h[7]);
}

static void test_cylinder_walls(void)
{
    /* axis along +Y: the right wall is X = 0.4 on the cylinder's lines */
    const double o[3] = {0.0, 0.0, 0.0}, ax[3] = {0.0, 1.0, 0.0};
    double lo, hi;
    int hit = rf_head_line(&CYL, o, ax, 0, -0.7, 0.0, &lo, &hi);
    CHECK(hit && fabs(hi - 0.4) < 1e-14 && fabs(lo + 0.4) < 1e-14, "wall %g %g", lo, hi);
    hit = rf_head_line(&CYL, o, ax, 0, -1.01, 0.0, &lo, &hi);
    CHECK(!hit, "behind the back face");
    hit = rf_head_line(&CYL, o, ax, 2, 0.0, -0.2, &lo, &hi);
    CHECK(hit && fabs(hi - sqrt(0.16 - 0.04)) < 1e-14, "crown top %g", hi);
    /* a tilted axis: the back disc's top edge is the highest point behind */
    const double t = 0.3, ax2[3] = {0.0, cos(t), sin(t)};
    hit = rf_head_line(&CYL, o, ax2, 2, 0.0, -1.0 * cos(t) - 0.4 * sin(t), &lo, &hi);
    CHECK(hit && fabs(hi - (-1.0 * sin(t) + 0.4 * cos(t))) < 1e-12, "rim %g", hi);
}

static void test_bad_input(void)
{
    const double o[3] = {0.0, 0.0, 0.0}, ax[3] = {0.0, 2.0, 0.0}, ax1[3] = {0.0, 1.0, 0.0};
    double g[2] = {0.0, 1.0}, bad[2] = {1.0, 0.0}, h[4];
    unsigned char cov[4];
    CHECK(rf_heightmap(&BALL, 1, o, ax, 2, 1, 2, g, 2, g, 0.0, h, cov, NULL, NULL) == RF_ERR_BAD_INPUT,
          "non-unit axis");
    CHECK(rf_heightmap(&BALL, 1, o, ax1, 2, 1, 2, bad, 2, g, 0.0, h, cov, NULL, NULL) == RF_ERR_BAD_INPUT,
          "unsorted grid");
    CHECK(rf_heightmap(&BALL, 1, o, ax1, 3, 1, 2, g, 2, g, 0.0, h, cov, NULL, NULL) == RF_ERR_BAD_INPUT,
          "axis 3");
    CHECK(rf_heightmap(&BALL, 1, o, ax1, 2, 0, 2, g, 2, g, 0.0, h, cov, NULL, NULL) == RF_ERR_BAD_INPUT,
          "sign 0");
    rf_head_solid neg = BALL;
    neg.r1 = -1.0;
    CHECK(rf_heightmap(&neg, 1, o, ax1, 2, 1, 2, g, 2, g, 0.0, h, cov, NULL, NULL) == RF_ERR_BAD_INPUT,
          "negative radius");
    CHECK(rf_heightmap(&BALL, 0, NULL, NULL, 2, 1, 2, g, 2, g, 5.0, h, cov, NULL, NULL) == RF_OK &&
              h[0] == 5.0 && cov[3] == 0,
          "no poses: all fill");
}

int main(void)
{
    test_ball();
    test_cylinder_walls();
    test_bad_input();
    printf("%d passed, %d failed\n", n_pass, n_fail);
    return n_fail != 0;
}

/* soak_scenario.c — the soak flight's timeline: parser, reference r(t) with derivatives to the
 * fourth, wind F_d(t); see soak_scenario.h. */
#include "soak_scenario.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define SOAK_PI 3.14159265358979323846

static const char *const FAULT_NAMES[SOAK_FAULT_KINDS] = {"nan_p", "nan_v", "nan_q", "nan_w",
                                                          "freeze_q", "dt_spike"};

const char *soak_fault_name(soak_fault_kind k)
{
  return (k >= 0 && k < SOAK_FAULT_KINDS) ? FAULT_NAMES[k] : "unknown";
}

/* --- the rest-to-rest step S of degree 9 and its derivatives ------------------------------- */

/* d^j/dt^j of S((t - t0) / T), j = 0..4, into s[5]. */
static void smooth_step(double t, double t0, double T, double s[5])
{
  static const double c[10] = {0, 0, 0, 0, 0, 126, -420, 540, -315, 70};
  double tau, scale = 1.0;
  int j, k;
  if (T <= 0.0) { /* an instantaneous step (T = 0) */
    for (j = 0; j < 5; ++j) s[j] = 0.0;
    s[0] = t >= t0 ? 1.0 : 0.0;
    return;
  }
  tau = (t - t0) / T;
  for (j = 0; j < 5; ++j) s[j] = 0.0;
  if (tau <= 0.0) return;
  if (tau >= 1.0) {
    s[0] = 1.0;
    return;
  }
  for (j = 0; j < 5; ++j) {
    double acc = 0.0;
    for (k = 9; k >= j; --k) { /* Horner on sum_k c_k k!/(k-j)! tau^(k-j) */
      double f = 1.0;
      int m;
      for (m = 0; m < j; ++m) f *= (double)(k - m);
      acc = acc * tau + c[k] * f;
    }
    s[j] = acc * scale;
    scale /= T;
  }
}

void soak_reference(const soak_scenario *sc, double t, double ref[5][3])
{
  static const double binom[5][5] = {{1, 0, 0, 0, 0}, {1, 1, 0, 0, 0}, {1, 2, 1, 0, 0},
                                     {1, 3, 3, 1, 0}, {1, 4, 6, 4, 1}};
  double prev[3], s[5];
  int i, j, k, n;
  memset(ref, 0, 15 * sizeof(double));
  for (i = 0; i < 3; ++i) ref[0][i] = prev[i] = sc->waypoint0[i];
  for (k = 0; k < sc->n_moves; ++k) {
    const soak_step_event *e = &sc->moves[k];
    smooth_step(t, e->t0, e->T, s);
    for (j = 0; j < 5; ++j)
      for (i = 0; i < 3; ++i) ref[j][i] += (e->x[i] - prev[i]) * s[j];
    for (i = 0; i < 3; ++i) prev[i] = e->x[i];
  }
  for (k = 0; k < sc->n_circles; ++k) {
    const soak_circle *c = &sc->circles[k];
    double a_on[5], a_off[5], A[5], cs[5][2], wpow = 1.0;
    if (t <= c->t_on) continue;
    smooth_step(t, c->t_on, c->T_ramp, a_on);
    smooth_step(t, c->t_off, c->T_ramp, a_off);
    for (j = 0; j < 5; ++j) A[j] = c->radius * (a_on[j] - a_off[j]);
    /* d^m/dt^m (cos wt, sin wt) = w^m (cos(wt + m pi/2), sin(wt + m pi/2)) */
    for (j = 0; j < 5; ++j) {
      double ph = c->omega * t + (double)j * (SOAK_PI / 2.0);
      cs[j][0] = wpow * cos(ph);
      cs[j][1] = wpow * sin(ph);
      wpow *= c->omega;
    }
    /* Leibniz: (A c)^(n) = sum_j C(n, j) A^(j) c^(n - j) */
    for (n = 0; n < 5; ++n)
      for (j = 0; j <= n; ++j) {
        ref[n][0] += binom[n][j] * A[j] * cs[n - j][0];
        ref[n][1] += binom[n][j] * A[j] * cs[n - j][1];
      }
  }
}

void soak_wind(const void *ctx, double t, double F[3])
{
  const soak_scenario *sc = (const soak_scenario *)ctx;
  double prev[3], s[5];
  int i, k;
  for (i = 0; i < 3; ++i) F[i] = prev[i] = sc->wind0[i];
  for (k = 0; k < sc->n_winds; ++k) {
    const soak_step_event *e = &sc->winds[k];
    smooth_step(t, e->t0, e->T, s);
    for (i = 0; i < 3; ++i) {
      F[i] += (e->x[i] - prev[i]) * s[0];
      prev[i] = e->x[i];
    }
  }
}

/* --- the parser ----------------------------------------------------------------------------- */

typedef struct {
  FILE *f;
  int line;
} lexer;

/* Next whitespace-separated word, skipping '#' comments; 0 at end of file. */
static int next_word(lexer *lx, char *w, size_t cap)
{
  int ch;
  size_t n = 0;
  for (;;) {
    ch = fgetc(lx->f);
    if (ch == EOF) return 0;
    if (ch == '\n') lx->line++;
    if (ch == '#') {
      while ((ch = fgetc(lx->f)) != EOF && ch != '\n') {
      }
      if (ch == '\n') lx->line++;
      continue;
    }
    if (ch != ' ' && ch != '\t' && ch != '\n' && ch != '\r') break;
  }
  while (ch != EOF && ch != ' ' && ch != '\t' && ch != '\n' && ch != '\r') {
    if (n + 1 < cap) w[n++] = (char)ch;
    ch = fgetc(lx->f);
  }
  if (ch == '\n') lx->line++;
  w[n] = '\0';
  return 1;
}

static int read_numbers(lexer *lx, const char *key, double *out, int n)
{
  char w[128], *end;
  int i;
  for (i = 0; i < n; ++i) {
    if (!next_word(lx, w, sizeof w)) {
      fprintf(stderr, "soak scenario line %d: '%s' needs %d numbers, got %d\n", lx->line, key,
              n, i);
      return 0;
    }
    out[i] = strtod(w, &end);
    if (*end != '\0' || !isfinite(out[i])) {
      fprintf(stderr, "soak scenario line %d: '%s': '%s' is not a finite number\n", lx->line,
              key, w);
      return 0;
    }
  }
  return 1;
}

static int room(int n, const char *key, int line)
{
  if (n >= SOAK_MAX_EVENTS) {
    fprintf(stderr, "soak scenario line %d: more than %d '%s' lines\n", line, SOAK_MAX_EVENTS,
            key);
    return 0;
  }
  return 1;
}

int soak_scenario_read(FILE *f, soak_scenario *sc)
{
  lexer lx;
  char w[128];
  double tmp[16];
  int seen_params = 0, seen_run = 0, seen_start = 0;
  lx.f = f;
  lx.line = 1;
  memset(sc, 0, sizeof *sc);
  while (next_word(&lx, w, sizeof w)) {
    if (strcmp(w, "params") == 0) {
      if (!read_numbers(&lx, w, sc->prm, VTOLGEN_RT_PARAMS_SIZE)) return 0;
      seen_params = 1;
    } else if (strcmp(w, "plant") == 0) {
      if (!read_numbers(&lx, w, tmp, 3)) return 0;
      sc->eps_M = tmp[0];
      sc->lever_arm = tmp[1];
      sc->coupling = tmp[2] != 0.0;
    } else if (strcmp(w, "run") == 0) {
      if (!read_numbers(&lx, w, tmp, 6)) return 0;
      sc->duration = tmp[0];
      sc->rate = tmp[1];
      sc->substeps = (int)tmp[2];
      sc->window_pre = tmp[3];
      sc->window_post = tmp[4];
      sc->band = tmp[5];
      if (!(sc->band >= 0.0) || !(sc->duration > 0.0) || !(sc->rate > 0.0) || sc->substeps < 1 || sc->substeps > 100
          || !(sc->window_pre > 0.0) || !(sc->window_post > 0.0)) {
        fprintf(stderr, "soak scenario line %d: 'run' needs duration > 0, rate > 0, "
                        "1 <= substeps <= 100, windows > 0, band >= 0\n", lx.line);
        return 0;
      }
      seen_run = 1;
    } else if (strcmp(w, "start") == 0) {
      if (!read_numbers(&lx, w, sc->start, 13)) return 0;
      seen_start = 1;
    } else if (strcmp(w, "estimates0") == 0) {
      if (!read_numbers(&lx, w, sc->estimates0, 9)) return 0;
      sc->has_estimates0 = 1;
    } else if (strcmp(w, "length_unit") == 0) {
      if (!read_numbers(&lx, w, &sc->length_unit, 1)) return 0;
      if (!(sc->length_unit > 0.0)) { /* finite: read_numbers */
        fprintf(stderr, "soak scenario line %d: 'length_unit' needs a number of metres > 0\n",
                lx.line);
        return 0;
      }
      sc->has_length_unit = 1;
    } else if (strcmp(w, "waypoint0") == 0) {
      if (!read_numbers(&lx, w, sc->waypoint0, 3)) return 0;
    } else if (strcmp(w, "wind0") == 0) {
      if (!read_numbers(&lx, w, sc->wind0, 3)) return 0;
    } else if (strcmp(w, "move") == 0 || strcmp(w, "wind") == 0) {
      int is_move = w[0] == 'm';
      int *n = is_move ? &sc->n_moves : &sc->n_winds;
      soak_step_event *e;
      if (!room(*n, w, lx.line) || !read_numbers(&lx, w, tmp, 5)) return 0;
      e = is_move ? &sc->moves[*n] : &sc->winds[*n];
      e->t0 = tmp[0];
      e->T = tmp[1];
      e->x[0] = tmp[2];
      e->x[1] = tmp[3];
      e->x[2] = tmp[4];
      if (!(e->T >= 0.0)) {
        fprintf(stderr, "soak scenario line %d: '%s' needs a transition time >= 0\n", lx.line, w);
        return 0;
      }
      (*n)++;
    } else if (strcmp(w, "circle") == 0) {
      soak_circle *c;
      if (!room(sc->n_circles, w, lx.line) || !read_numbers(&lx, w, tmp, 5)) return 0;
      c = &sc->circles[sc->n_circles++];
      c->t_on = tmp[0];
      c->t_off = tmp[1];
      c->T_ramp = tmp[2];
      c->radius = tmp[3];
      c->omega = tmp[4];
      if (!(c->T_ramp > 0.0) || !(c->t_off >= c->t_on + c->T_ramp)) {
        fprintf(stderr, "soak scenario line %d: 'circle' needs T_ramp > 0 and t_off >= t_on + "
                        "T_ramp\n", lx.line);
        return 0;
      }
    } else if (strcmp(w, "fault") == 0) {
      soak_fault *ft;
      int k;
      if (!room(sc->n_faults, w, lx.line) || !next_word(&lx, w, sizeof w)) return 0;
      for (k = 0; k < SOAK_FAULT_KINDS; ++k)
        if (strcmp(w, FAULT_NAMES[k]) == 0) break;
      if (k == SOAK_FAULT_KINDS) {
        fprintf(stderr, "soak scenario line %d: unknown fault kind '%s'\n", lx.line, w);
        return 0;
      }
      if (!read_numbers(&lx, "fault", tmp, 3)) return 0;
      ft = &sc->faults[sc->n_faults++];
      ft->kind = (soak_fault_kind)k;
      ft->t0 = tmp[0];
      ft->duration = tmp[1];
      ft->arg = tmp[2];
      if (!(ft->duration > 0.0)) {
        fprintf(stderr, "soak scenario line %d: a fault needs a duration > 0\n", lx.line);
        return 0;
      }
    } else {
      fprintf(stderr, "soak scenario line %d: unknown key '%s'\n", lx.line, w);
      return 0;
    }
  }
  if (!seen_params || !seen_run || !seen_start) {
    fprintf(stderr, "soak scenario: 'params', 'run' and 'start' are required\n");
    return 0;
  }
  return 1;
}

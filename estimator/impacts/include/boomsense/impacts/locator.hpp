// Impact location along the boom from what each unit saw of an event.
//
// Spans and positions follow INTERFACES section 4: span k lies between unit
// k and k+1; position runs from 0 at unit k to 1 at unit k+1 along the centre
// line. Every locator here works in (span, position), never in metres, so
// an error in the tables' distances (a clamp not where the drawing says, the
// real length of the tool's pole) cannot bias it; only span 2, the
// telescope, changes length while the crane works (WaveModel::span2_scale).
//
//  - DesignDocumentLocator: section 4.4.2 as written: the hand-tuned side
//    rules per primary unit, then a line from the time difference (primary ->
//    neighbour on that side) to the position, one line per (primary, side).
//  - WaveModel (ours): a strike at (k, p) reaches unit u at
//        t_u = t0 + sum_j c_j(k, p, u) T_j + d_u + b / snr_u + e_u
//    where c_j is the share of span j on the path (p or 1 - p for the struck
//    span, 1 for each span crossed whole), T_j the span's travel time, d_u the
//    unit's latency (its clock's error, its mounting), b / snr_u the lateness
//    of a pick on a weak signal, and e_u ~ N(0, s0^2 + (c / snr_u)^2). Its
//    peak obeys
//        log A_u = log S + g_u - sum_j c_j(k, p, u) beta_j + n_u
//    with g_u the unit's coupling, beta_j the span's attenuation and n_u ~
//    N(0, sigma_a^2). Both are linear in their unknowns given (k, p), so the
//    calibration strikes (known (k, p)) fit them by iteratively reweighted
//    least squares; an event is located by the (k, p) that minimises the
//    Huber cost of both residual sets with t0 and log S eliminated. Optionally
//    the position within the chosen span is then refined by a ridge
//    regression on (t_k - t_k+1, log A_k / A_k+1) fitted per span: near the
//    tool's pivot and beyond unit 5 (where unit 6, on the chassis, hears
//    nothing) the travel model's uniform-wave assumption is weakest.
//  Which of these (and which terms) a crane gets is decided by leave-one-
//  series-out cross-validation over its calibration strikes
//  (locator_selection.hpp).
//
// One file pair per part: locator_types (spans, locations, strikes),
// design_document_locator, wave_model (fit and run time apart),
// span2_tracker; this header includes them all.
#pragma once

#include "boomsense/impacts/design_document_locator.hpp"
#include "boomsense/impacts/locator_types.hpp"
#include "boomsense/impacts/span2_tracker.hpp"
#include "boomsense/impacts/wave_model.hpp"

/* Where the controller's fields sit in its structs, for the emulator (firmware/emulator.py) that calls the
 * step directly: read from the ELF, so the Python side never guesses the target's struct layout. */
#include <stddef.h>
#include "rmc_fw_controller.h"

#define RMC_FW_NONE 0xFFFFu

#if defined(RMC_FW_LAW_resolved) || defined(RMC_FW_LAW_resolved_fd)
#define RMC_FW_OFF_RHO_DDOT offsetof(rmc_fw_input, rho_ddot_d)
#define RMC_FW_OFF_ETA_D offsetof(rmc_fw_output, eta_d)
#define RMC_FW_OFF_PSI_HOLD offsetof(rmc_fw_state, psi_hold)
#define RMC_FW_OFF_Q6_SEED offsetof(rmc_fw_state, q6_seed)
#define RMC_FW_OFF_BRANCH offsetof(rmc_fw_state, branch)
#define RMC_FW_OFF_GAIN offsetof(rmc_fw_state, k1)
#else
#define RMC_FW_OFF_PSI_HOLD RMC_FW_NONE
#define RMC_FW_OFF_Q6_SEED RMC_FW_NONE
#define RMC_FW_OFF_BRANCH RMC_FW_NONE
#define RMC_FW_OFF_GAIN offsetof(rmc_fw_state, k2)
#define RMC_FW_OFF_RHO_DDOT RMC_FW_NONE
#define RMC_FW_OFF_ETA_D RMC_FW_NONE
#endif
#if defined(RMC_FW_LAW_resolved_fd) /* the difference feedforward's history */
#define RMC_FW_OFF_ETA_D_PREV offsetof(rmc_fw_state, eta_d_prev)
#define RMC_FW_OFF_D_PREV offsetof(rmc_fw_state, d_prev)
#define RMC_FW_OFF_FF_COUNT offsetof(rmc_fw_state, ff_count)
#else
#define RMC_FW_OFF_ETA_D_PREV RMC_FW_NONE
#define RMC_FW_OFF_D_PREV RMC_FW_NONE
#define RMC_FW_OFF_FF_COUNT RMC_FW_NONE
#endif

typedef struct {
    uint16_t version;
    uint8_t real_size, real_is_integer;
    uint16_t input_size, state_size, output_size;
    uint16_t in_eta, in_rho_d, in_rho_dot_d, in_rho_ddot_d;
    uint16_t st_psi_hold, st_q6_seed, st_branch, st_gain; /* gain: k1 (resolved laws) or k2 (pinv) */
    uint16_t out_xi, out_kappa, out_eta_d;
    uint16_t st_eta_d_prev, st_d_prev, st_ff_count; /* version 2: resolved_fd's history */
} rmc_fw_layout_t;

__attribute__((used, section(".rodata.rmc_fw_layout")))
const rmc_fw_layout_t rmc_fw_layout = {
    .version = 2,
    .real_size = sizeof(rmc_fw_real),
    .real_is_integer = (rmc_fw_real)0.5 == 0,
    .input_size = sizeof(rmc_fw_input),
    .state_size = sizeof(rmc_fw_state),
    .output_size = sizeof(rmc_fw_output),
    .in_eta = offsetof(rmc_fw_input, eta),
    .in_rho_d = offsetof(rmc_fw_input, rho_d),
    .in_rho_dot_d = offsetof(rmc_fw_input, rho_dot_d),
    .in_rho_ddot_d = RMC_FW_OFF_RHO_DDOT,
    .st_psi_hold = RMC_FW_OFF_PSI_HOLD,
    .st_q6_seed = RMC_FW_OFF_Q6_SEED,
    .st_branch = RMC_FW_OFF_BRANCH,
    .st_gain = RMC_FW_OFF_GAIN,
    .out_xi = offsetof(rmc_fw_output, xi),
    .out_kappa = offsetof(rmc_fw_output, kappa),
    .out_eta_d = RMC_FW_OFF_ETA_D,
    .st_eta_d_prev = RMC_FW_OFF_ETA_D_PREV,
    .st_d_prev = RMC_FW_OFF_D_PREV,
    .st_ff_count = RMC_FW_OFF_FF_COUNT,
};

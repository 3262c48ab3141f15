/* Picks the generated controller the image is built with: the build passes -DRMC_FW_LAW_<law>,
 * -DRMC_FW_CTRL=<law>_<variant> (e.g. resolved_fx) and -DRMC_FW_HEADER="rmc_<law>_<variant>.h". */
#ifndef RMC_FW_CONTROLLER_H
#define RMC_FW_CONTROLLER_H

#include <stdint.h>

#define RMC_FW_PASTE3(a, b, c) a##b##c
#define RMC_FW_NAME3(a, b, c) RMC_FW_PASTE3(a, b, c)
#define RMC_FW_API(suffix) RMC_FW_NAME3(rmc_, RMC_FW_CTRL, suffix)

#include RMC_FW_HEADER

typedef RMC_FW_API(_real) rmc_fw_real;
typedef RMC_FW_API(_input) rmc_fw_input;
typedef RMC_FW_API(_state) rmc_fw_state;
typedef RMC_FW_API(_output) rmc_fw_output;
#define rmc_fw_init RMC_FW_API(_init)
#define rmc_fw_step RMC_FW_API(_step)

#if defined(RMC_FW_LAW_resolved) || defined(RMC_FW_LAW_resolved_fd)
#define RMC_FW_HAS_RHO_DDOT 1 /* only the resolved laws take the trajectory's second derivative */
#define RMC_FW_HAS_ETA_D 1
#endif

#endif

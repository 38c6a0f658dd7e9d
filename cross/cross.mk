# Cross targets (docs/deploy.md): the generated C API of the R-50 paper design
# built for x86-64 (the golden), aarch64 and armhf Linux (qemu-user) and Cortex-M7/M4F bare metal
# (qemu-system-arm), every output record compared bit for bit, then the footprint tables and the
# worst case per step over the stress streams (cross/footprint.py: fails on an unmet goal). Also one C
# API of three R-50-sized channels, replayed on every target the same way (channels).
# Run from the repository root: make cross (the Makefile sets up the packages and .venv first).
SHELL := /bin/bash
.SHELLFLAGS := -o pipefail -c
VPY ?= $(CURDIR)/.venv/bin/python
B ?= build/cross
NAME := r50
EIGEN := /usr/include/eigen3
# The project's flags: -std=c++17, -O2, no contraction, no fast-math, the warning set.
WARN := -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Werror
FLAGS := -O2 -ffp-contract=off -fno-fast-math $(WARN)
QEMU_TIMEOUT := timeout 300
SCALARS := double float
TRACES := paper random

.PHONY: all linux firmware channels footprint
.DELETE_ON_ERROR:
.SECONDARY:

all: linux firmware channels footprint

# ---- generated code and traces
$(B)/$(NAME).design: $(wildcard python/aofc_rt/*.py)
	mkdir -p $(@D)
	cd /tmp && $(VPY) -c "from aofc_rt import r50; r50.paper_design().save_text('$(CURDIR)/$@')"

$(B)/gen/%/$(NAME).cpp: $(B)/$(NAME).design python/aofc_rt/export.py python/aofc_rt/c_api.py \
  $(wildcard python/aofc_rt/c_api_template/*)
	$(VPY) -m aofc_rt.export $< --name $(NAME) --out $(@D) --scalar $* >/dev/null
	touch $@

$(B)/traces/.done: cross/traces.py $(B)/$(NAME).design
	cd /tmp && $(VPY) $(CURDIR)/cross/traces.py write $(CURDIR)/$(B)/traces
	touch $@

# The stress streams' variants of the design (cross/traces.py STREAMS), exported under their own
# names into the same folders: W_max = V_max = 0.02 (r50p), subnormal W0 and V0 (r50a, per scalar).
VARIANTS := r50p r50a
DESIGN_r50p = $(B)/traces/stress/projection.design
DESIGN_r50a = $(B)/traces/stress/anchors_$(1).design
define variant_rules
$(B)/gen/$(2)/$(1).cpp: $(B)/traces/.done python/aofc_rt/export.py python/aofc_rt/c_api.py \
  $(wildcard python/aofc_rt/c_api_template/*)
	$(VPY) -m aofc_rt.export $(call DESIGN_$(1),$(2)) --name $(1) --out $$(@D) --scalar $(2) >/dev/null
	touch $$@
endef
$(foreach v,$(VARIANTS),$(foreach s,$(SCALARS),$(eval $(call variant_rules,$(v),$(s)))))

# The stress inputs and the streams' X-macro, per scalar, for the firmware.
$(B)/traces/stress_%.h: $(B)/traces/.done
	$(VPY) cross/traces.py stress-header $@ $(B)/traces/stress $*

CORE := $(wildcard cpp/include/aofc/*.hpp)
API_SRC := cross/replay.c cross/replay.h
# $(call api_flags,SCALAR): the generated header for cross/replay.c
api_flags = -I$(B)/gen/$(1) -Icross -DCROSS_HEADER='"$(NAME).h"' -DCROSS_NAME=$(NAME)

# ---- Linux: x86-64 native, aarch64 and armhf static under qemu-user
LINUX := x86 aarch64 armhf
PREFIX_x86 :=
PREFIX_aarch64 := aarch64-linux-gnu-
PREFIX_armhf := arm-linux-gnueabihf-
RUN_x86 :=
RUN_aarch64 := qemu-aarch64
RUN_armhf := qemu-arm

# $(call linux_rules,ARCH,SCALAR)
define linux_rules
$(B)/$(1)_$(2)/replay: cross/linux_main.c $(API_SRC) $(B)/gen/$(2)/$(NAME).cpp $(CORE)
	mkdir -p $$(@D)
	$(PREFIX_$(1))g++ -std=c++17 $(FLAGS) -I$(B)/gen/$(2) -Icpp/include -isystem $(EIGEN) -c $(B)/gen/$(2)/$(NAME).cpp -o $$(@D)/$(NAME).o
	$(PREFIX_$(1))gcc -std=c11 $(FLAGS) $(call api_flags,$(2)) -c cross/replay.c -o $$(@D)/replay.o
	$(PREFIX_$(1))gcc -std=c11 $(FLAGS) $(call api_flags,$(2)) -c cross/linux_main.c -o $$(@D)/main.o
	$(PREFIX_$(1))g++ -static $$(@D)/main.o $$(@D)/replay.o $$(@D)/$(NAME).o -o $$@

$(B)/$(1)_$(2)/.ran: $(B)/$(1)_$(2)/replay $(B)/traces/.done
	$(foreach t,$(TRACES),$(RUN_$(1)) $$< $(B)/traces/$(t)_$(2).trc $$(@D)/$(t).out &&) true
	touch $$@
endef
$(foreach a,$(LINUX),$(foreach s,$(SCALARS),$(eval $(call linux_rules,$(a),$(s)))))

# Golden: x86's outputs; x86 double also equals the NumPy reference (traces.py wrote its outputs).
linux: $(foreach a,$(LINUX),$(foreach s,$(SCALARS),$(B)/$(a)_$(s)/.ran))
	@echo "cross: Linux targets, every output record against the golden:"
	@rc=0; \
	for t in $(TRACES); do $(VPY) cross/traces.py compare $(B)/traces/python/$${t}_double.out $(B)/x86_double/$$t.out || rc=1; done; \
	for a in aarch64 armhf; do for s in $(SCALARS); do for t in $(TRACES); do \
	  $(VPY) cross/traces.py compare $(B)/x86_$$s/$$t.out $(B)/$${a}_$$s/$$t.out || rc=1; done; done; done; \
	exit $$rc

# ---- Cortex-M bare metal under qemu-system-arm
FIRMWARE := m7_double m7_float m4_float
ARCH_m7 := -mthumb -mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard
ARCH_m4 := -mthumb -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard
MACHINE_m7 := mps2-an500
MACHINE_m4 := mps2-an386
# -fno-math-errno: sqrt is the FPU's instruction alone; otherwise GCC calls libm's sqrt (and its
# errno) on a NaN result, a callee the static stack bound cannot see into.
FW_FLAGS := $(FLAGS) -fno-math-errno -ffunction-sections -fdata-sections -DNDEBUG -fstack-usage \
  -fcallgraph-info=su
# The generated code again without -DNDEBUG: it must build to the same image (footprint.py compares).
FW_FLAGS_ASSERT := $(filter-out -DNDEBUG,$(FW_FLAGS))
FW_CXX := -std=c++17 -fno-exceptions -fno-rtti
# Any heap in the image fails the link: these symbols are wrapped and no __wrap_ one exists.
NO_HEAP := $(foreach f,malloc calloc realloc free _malloc_r _calloc_r _realloc_r _free_r,-Wl,--wrap=$(f))
FW_LINK := -nostartfiles -T cross/fw/link.ld --specs=nano.specs --specs=nosys.specs -Wl,--gc-sections $(NO_HEAP)
FW_SRC := cross/fw/startup.c cross/fw/semihost.h cross/fw/link.ld

$(B)/x86_%/golden.h: $(B)/x86_%/.ran cross/traces.py
	$(VPY) cross/traces.py header $@ $(foreach t,$(TRACES),$(t)=$(B)/traces/$(t)_$*.trc:$(B)/x86_$*/$(t).out)

# $(call fw_api_rules,CPU,SCALAR,API): the generated code of one design (NAME or a variant), and
# cross/fw/timing.c on it.
define fw_api_rules
$(B)/fw_$(1)_$(2)/$(3).o: $(B)/gen/$(2)/$(3).cpp $(CORE)
	mkdir -p $$(@D)
	cd $$(@D) && arm-none-eabi-g++ $(FW_CXX) $(ARCH_$(1)) $(FW_FLAGS) -I$(CURDIR)/$(B)/gen/$(2) -I$(CURDIR)/cpp/include \
	  -isystem $(EIGEN) -c $(CURDIR)/$(B)/gen/$(2)/$(3).cpp -o $(3).o
$(B)/fw_$(1)_$(2)/fw/timing_$(3).o: cross/fw/timing.c cross/fw/measure.h $(API_SRC) $(B)/gen/$(2)/$(3).cpp
	mkdir -p $$(@D)
	arm-none-eabi-gcc -std=c11 $(ARCH_$(1)) $(FW_FLAGS) -I$(B)/gen/$(2) -Icross -Icross/fw -DCROSS_HEADER='"$(3).h"' \
	  -DCROSS_NAME=$(3) -c $$< -o $$@
endef
STRESS_OBJ := $(foreach a,$(NAME) $(VARIANTS),fw/timing_$(a).o) $(addsuffix .o,$(VARIANTS))

# $(call fw_rules,CPU,SCALAR)
define fw_rules
$(B)/fw_$(1)_$(2)/%.o: cross/%.c $(API_SRC) $(FW_SRC) cross/fw/measure.h $(B)/gen/$(2)/$(NAME).cpp $(B)/x86_$(2)/golden.h \
  $(B)/traces/stress_$(2).h
	mkdir -p $$(@D)
	arm-none-eabi-gcc -std=c11 $(ARCH_$(1)) $(FW_FLAGS) $(call api_flags,$(2)) -Icross/fw -I$(B)/x86_$(2) -I$(B)/traces \
	  -DCROSS_GOLDEN='"golden.h"' -DCROSS_STRESS='"stress_$(2).h"' -c $$< -o $$@
$(B)/fw_$(1)_$(2)/fw/sizes.o: cross/fw/sizes.cpp $(B)/gen/$(2)/$(NAME).cpp $(CORE)
	mkdir -p $$(@D)
	arm-none-eabi-g++ $(FW_CXX) $(ARCH_$(1)) $(FW_FLAGS) -I$(B)/gen/$(2) -Icpp/include -isystem $(EIGEN) \
	  -DCROSS_HPP='"$(NAME).hpp"' -DCROSS_NAME=$(NAME) -c $$< -o $$@
$(B)/fw_$(1)_$(2)/fp%.o: cross/fw/fp_main.c $(API_SRC) $(B)/gen/$(2)/$(NAME).cpp
	mkdir -p $$(@D)
	arm-none-eabi-gcc -std=c11 $(ARCH_$(1)) $(FW_FLAGS) $(call api_flags,$(2)) -DFP_VARIANT=$$* -c $$< -o $$@
$(B)/fw_$(1)_$(2)/fw.elf: $(addprefix $(B)/fw_$(1)_$(2)/,fw/startup.o fw/fw_main.o fw/sizes.o replay.o $(NAME).o $(STRESS_OBJ))
	arm-none-eabi-g++ $(ARCH_$(1)) $(FW_LINK) -Wl,-Map=$$(@D)/fw.map $$^ -o $$@
$(B)/fw_$(1)_$(2)/fp0.elf: $(addprefix $(B)/fw_$(1)_$(2)/,fw/startup.o fp0.o)
	arm-none-eabi-g++ $(ARCH_$(1)) $(FW_LINK) -Wl,-Map=$$(@D)/fp0.map $$^ -o $$@
$(B)/fw_$(1)_$(2)/fp%.elf: $(addprefix $(B)/fw_$(1)_$(2)/,fw/startup.o fp%.o $(NAME).o)
	arm-none-eabi-g++ $(ARCH_$(1)) $(FW_LINK) -Wl,-Map=$$(@D)/fp$$*.map $$^ -o $$@
# fp1/fp2 with NAME.o built without -DNDEBUG (every other object as above), linked under the same
# no-heap rule: an assertion that pulled in printf or malloc would fail this link.
$(B)/fw_$(1)_$(2)/assert/$(NAME).o: $(B)/gen/$(2)/$(NAME).cpp $(CORE)
	mkdir -p $$(@D)
	cd $$(@D) && arm-none-eabi-g++ $(FW_CXX) $(ARCH_$(1)) $(FW_FLAGS_ASSERT) -I$(CURDIR)/$(B)/gen/$(2) \
	  -I$(CURDIR)/cpp/include -isystem $(EIGEN) -c $(CURDIR)/$(B)/gen/$(2)/$(NAME).cpp -o $(NAME).o
$(B)/fw_$(1)_$(2)/assert/fp%.elf: $(addprefix $(B)/fw_$(1)_$(2)/,fw/startup.o fp%.o assert/$(NAME).o)
	arm-none-eabi-g++ $(ARCH_$(1)) $(FW_LINK) -Wl,-Map=$$(@D)/fp$$*.map $$^ -o $$@
# The image replays both traces and exits qemu with its status (0: every record equal).
$(B)/fw_$(1)_$(2)/fw.log: $(B)/fw_$(1)_$(2)/fw.elf $(B)/fw_$(1)_$(2)/fp0.elf $(B)/fw_$(1)_$(2)/fp1.elf $(B)/fw_$(1)_$(2)/fp2.elf
	cd $$(@D) && $(QEMU_TIMEOUT) qemu-system-arm -M $(MACHINE_$(1)) -nographic -semihosting -icount shift=0 \
	  -kernel fw.elf > fw.log.tmp 2>&1 || { rc=$$$$?; cat fw.log.tmp; echo "cross: fw_$(1)_$(2) failed (exit status $$$$rc)"; exit 1; }
	mv $$@.tmp $$@
endef
$(eval $(call fw_rules,m7,double))
$(eval $(call fw_rules,m7,float))
$(eval $(call fw_rules,m4,float))
$(foreach f,$(FIRMWARE),$(foreach a,$(NAME) $(VARIANTS),$(eval $(call fw_api_rules,$(firstword $(subst _, ,$(f))),$(lastword $(subst _, ,$(f))),$(a)))))

# The heap guard itself: an image that calls malloc must not link.
$(B)/heap_guard.ok: cross/fw/heap_guard.c $(FW_SRC)
	mkdir -p $(@D)
	arm-none-eabi-gcc $(ARCH_m7) -O2 -Icross/fw -c cross/fw/heap_guard.c -o $(B)/heap_guard.o
	arm-none-eabi-gcc $(ARCH_m7) -O2 -Icross/fw -c cross/fw/startup.c -o $(B)/heap_guard_startup.o
	! arm-none-eabi-g++ $(ARCH_m7) $(FW_LINK) $(B)/heap_guard_startup.o $(B)/heap_guard.o -o $(B)/heap_guard.elf \
	  2> $(B)/heap_guard.log
	grep -q "undefined reference to .__wrap_malloc" $(B)/heap_guard.log
	touch $@

firmware: $(foreach f,$(FIRMWARE),$(B)/fw_$(f)/fw.log) $(B)/heap_guard.ok
	@echo "cross: Cortex-M firmware (self-check on FNV-1a 64 digests, then the records it wrote over semihosting):"
	@$(foreach f,$(FIRMWARE),grep -E "PASS|FAIL|mismatch" $(B)/fw_$(f)/fw.log | sed 's/^/  fw_$(f): /' &&) true
	@rc=0; for f in $(FIRMWARE); do for t in $(TRACES); do \
	  $(VPY) cross/traces.py compare $(B)/x86_$${f#*_}/$$t.out $(B)/fw_$$f/$$t.out || rc=1; done; done; \
	echo "  heap guard: an image calling malloc fails to link"; exit $$rc

ASSERT_IMAGES := $(foreach f,$(FIRMWARE),$(B)/fw_$(f)/assert/fp1.elf $(B)/fw_$(f)/assert/fp2.elf)

# ---- Several channels (docs/deploy.md, "Several channels"): one C API of three R-50-sized channels
# (cross/traces.py channel_designs), its trace replayed through cross/replay_multi.c on every target
# as the single channel's are: x86-64 double equals aofc_rt.MultiController, every other target
# x86-64's records of its scalar; the M7 double images give the three channels' footprint.
MULTI := r50m
MULTI_CH := $(foreach i,0 1 2,$(MULTI)_ch$(i))
# Both scalars on every Linux target; x86-64 float is also the M4F's golden.
MULTI_LINUX := x86_double x86_float aarch64_double aarch64_float armhf_double armhf_float
MULTI_FW := m7_double m4_float
MULTI_SRC := cross/replay_multi.c cross/replay_multi.h
multi_flags = -I$(B)/gen/$(1) -Icross -DCROSS_HEADER='"$(MULTI).h"' -DCROSS_NAME=$(MULTI) \
  -DCROSS_REPLAY='"replay_multi.h"'
# $(call multi_obj,DIR): the generated NAME.c and the channels' objects in DIR
multi_obj = $(addprefix $(1)/,$(MULTI).o $(addsuffix .o,$(MULTI_CH)))

$(B)/channels/.done: cross/traces.py $(wildcard python/aofc_rt/*.py)
	mkdir -p $(@D)
	cd /tmp && $(VPY) $(CURDIR)/cross/traces.py write-channels $(CURDIR)/$(@D)
	touch $@

$(B)/gen/%/$(MULTI).c: $(B)/channels/.done python/aofc_rt/export.py python/aofc_rt/c_api.py \
  $(wildcard python/aofc_rt/c_api_template/*)
	$(VPY) -m aofc_rt.export $(foreach i,0 1 2,$(B)/channels/ch$(i).design) --name $(MULTI) --out $(@D) \
	  --scalar $* >/dev/null
	touch $@

# The Linux replays compile the channels' .cpp as one translation unit: they share one set of
# Traits, so the core's templates compile once (the same code in a third of the time; channels of
# different Traits would not compile so). The firmware compiles them apart, as a flight build does.
$(B)/gen/%/$(MULTI)_unity.cpp: $(B)/gen/%/$(MULTI).c
	printf '#include "%s.cpp"\n' $(MULTI_CH) > $@

# $(call linux_multi_rules,ARCH,SCALAR): the channels with g++, NAME.c with gcc (C11).
define linux_multi_rules
$(B)/$(1)_$(2)/multi/channels.o: $(B)/gen/$(2)/$(MULTI)_unity.cpp $(CORE)
	mkdir -p $$(@D)
	$(PREFIX_$(1))g++ -std=c++17 $(FLAGS) -I$(B)/gen/$(2) -Icpp/include -isystem $(EIGEN) -c $$< -o $$@
$(B)/$(1)_$(2)/multi/replay: cross/linux_main.c $(MULTI_SRC) $(B)/$(1)_$(2)/multi/channels.o
	$(PREFIX_$(1))gcc -std=c11 $(FLAGS) -I$(B)/gen/$(2) -c $(B)/gen/$(2)/$(MULTI).c -o $$(@D)/$(MULTI).o
	$(PREFIX_$(1))gcc -std=c11 $(FLAGS) $(call multi_flags,$(2)) -c cross/replay_multi.c -o $$(@D)/replay.o
	$(PREFIX_$(1))gcc -std=c11 $(FLAGS) $(call multi_flags,$(2)) -c cross/linux_main.c -o $$(@D)/main.o
	$(PREFIX_$(1))g++ -static $$(@D)/main.o $$(@D)/replay.o $$(@D)/$(MULTI).o $$(@D)/channels.o -o $$@
$(B)/$(1)_$(2)/multi/.ran: $(B)/$(1)_$(2)/multi/replay $(B)/channels/.done
	$(RUN_$(1)) $$< $(B)/channels/channels_$(2).trc $$(@D)/channels.out
	touch $$@
endef
$(foreach t,$(MULTI_LINUX),$(eval $(call linux_multi_rules,$(firstword $(subst _, ,$(t))),$(lastword $(subst _, ,$(t))))))

$(B)/x86_%/multi/golden.h: $(B)/x86_%/multi/.ran cross/traces.py
	$(VPY) cross/traces.py header $@ channels=$(B)/channels/channels_$*.trc:$(B)/x86_$*/multi/channels.out

# $(call fw_multi_rules,CPU,SCALAR): the replay image (fw.elf) and the footprint images fpm0 (no
# controller), fpm1 (init + step), fpm2 (every function fp2 calls), as for one channel.
define fw_multi_rules
$(B)/fw_$(1)_$(2)/multi/%.o: $(B)/gen/$(2)/$(MULTI).c $(CORE)
	mkdir -p $$(@D)
	cd $$(@D) && arm-none-eabi-g++ $(FW_CXX) $(ARCH_$(1)) $(FW_FLAGS) -I$(CURDIR)/$(B)/gen/$(2) -I$(CURDIR)/cpp/include \
	  -isystem $(EIGEN) -c $(CURDIR)/$(B)/gen/$(2)/$$*.cpp -o $$*.o
$(B)/fw_$(1)_$(2)/multi/$(MULTI).o: $(B)/gen/$(2)/$(MULTI).c
	mkdir -p $$(@D)
	arm-none-eabi-gcc -std=c11 $(ARCH_$(1)) $(FW_FLAGS) -I$(B)/gen/$(2) -c $$< -o $$@
$(B)/fw_$(1)_$(2)/multi/replay.o: $(MULTI_SRC) $(B)/gen/$(2)/$(MULTI).c
	mkdir -p $$(@D)
	arm-none-eabi-gcc -std=c11 $(ARCH_$(1)) $(FW_FLAGS) $(call multi_flags,$(2)) -c cross/replay_multi.c -o $$@
$(B)/fw_$(1)_$(2)/multi/fwm_main.o: cross/fw/fwm_main.c cross/fw/measure.h cross/fw/semihost.h $(MULTI_SRC) \
  $(B)/x86_$(2)/multi/golden.h
	mkdir -p $$(@D)
	arm-none-eabi-gcc -std=c11 $(ARCH_$(1)) $(FW_FLAGS) $(call multi_flags,$(2)) -Icross/fw -I$(B)/x86_$(2)/multi \
	  -DCROSS_GOLDEN='"golden.h"' -c $$< -o $$@
$(B)/fw_$(1)_$(2)/multi/fpm%.o: cross/fw/fpm_main.c $(MULTI_SRC) $(B)/gen/$(2)/$(MULTI).c
	mkdir -p $$(@D)
	arm-none-eabi-gcc -std=c11 $(ARCH_$(1)) $(FW_FLAGS) $(call multi_flags,$(2)) -DFP_VARIANT=$$* -c $$< -o $$@
$(B)/fw_$(1)_$(2)/multi/fw.elf: $(addprefix $(B)/fw_$(1)_$(2)/,fw/startup.o multi/fwm_main.o multi/replay.o) \
  $(call multi_obj,$(B)/fw_$(1)_$(2)/multi)
	arm-none-eabi-g++ $(ARCH_$(1)) $(FW_LINK) -Wl,-Map=$$(@D)/fw.map $$^ -o $$@
$(B)/fw_$(1)_$(2)/multi/fpm0.elf: $(addprefix $(B)/fw_$(1)_$(2)/,fw/startup.o multi/fpm0.o)
	arm-none-eabi-g++ $(ARCH_$(1)) $(FW_LINK) -Wl,-Map=$$(@D)/fpm0.map $$^ -o $$@
$(B)/fw_$(1)_$(2)/multi/fpm%.elf: $(addprefix $(B)/fw_$(1)_$(2)/,fw/startup.o multi/fpm%.o) \
  $(call multi_obj,$(B)/fw_$(1)_$(2)/multi)
	arm-none-eabi-g++ $(ARCH_$(1)) $(FW_LINK) -Wl,-Map=$$(@D)/fpm$$*.map $$^ -o $$@
$(B)/fw_$(1)_$(2)/multi/fw.log: $(B)/fw_$(1)_$(2)/multi/fw.elf
	cd $$(@D) && $(QEMU_TIMEOUT) qemu-system-arm -M $(MACHINE_$(1)) -nographic -semihosting -icount shift=0 \
	  -kernel fw.elf > fw.log.tmp 2>&1 || { rc=$$$$?; cat fw.log.tmp; echo "cross: fw_$(1)_$(2)/multi failed (exit status $$$$rc)"; exit 1; }
	mv $$@.tmp $$@
endef
$(foreach f,$(MULTI_FW),$(eval $(call fw_multi_rules,$(firstword $(subst _, ,$(f))),$(lastword $(subst _, ,$(f))))))

channels: $(foreach t,$(MULTI_LINUX),$(B)/$(t)/multi/.ran) $(foreach f,$(MULTI_FW),$(B)/fw_$(f)/multi/fw.log)
	@echo "cross: several channels ($(MULTI), three R-50-sized channels), every output record against the golden:"
	@$(foreach f,$(MULTI_FW),grep -E "PASS|FAIL|mismatch" $(B)/fw_$(f)/multi/fw.log | sed 's/^/  fw_$(f): /' &&) true
	@rc=0; \
	$(VPY) cross/traces.py compare $(B)/channels/python/channels_double.out $(B)/x86_double/multi/channels.out || rc=1; \
	for t in $(filter-out x86_%,$(MULTI_LINUX)) $(addprefix fw_,$(MULTI_FW)); do \
	  $(VPY) cross/traces.py compare $(B)/x86_$${t##*_}/multi/channels.out $(B)/$$t/multi/channels.out || rc=1; done; \
	exit $$rc

MULTI_IMAGES := $(foreach i,0 1 2,$(B)/fw_m7_double/multi/fpm$(i).elf)

# The tables, and the check that the generated code's footprint does not depend on NDEBUG.
footprint: firmware channels $(ASSERT_IMAGES) $(MULTI_IMAGES)
	$(VPY) cross/footprint.py $(B)

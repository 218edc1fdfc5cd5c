# Sourced, not run: the one `padepth train` command line of the paper reproduction, shared by
# scripts/reproduce_paper.sh (every depth model of the tables) and scripts/pda_training_length.sh
# (which continues two of them). Keeping it in one place means a continued model is trained with
# exactly the flags it started with; the trainer's --resume fingerprint would refuse a mismatch anyway,
# but only after the fact.
#
#   paper_train_argv ARRAY PADEPTH DATA LISTS TRAINSET ARCH MODE SEED STEPS OUT
#
# Fills the array named ARRAY with the argv. The sizes come from the caller's configuration
# variables, the KEY=value pairs of a work folder's config.txt: BASE POOLINGS W H VAL_EVERY BATCH LR.
# TRAINSET picks LISTS/TRAINSET_train.txt and LISTS/TRAINSET_val.txt. Output flags (--quiet,
# --resume) are the caller's to add.
paper_train_argv() {
  local -n paper_argv_="$1"
  local padepth="$2" data="$3" lists="$4" trainset="$5" arch="$6" mode="$7" seed="$8" steps="$9" out="${10}"
  local v
  for v in BASE POOLINGS W H VAL_EVERY BATCH LR; do
    if [ -z "${!v:-}" ]; then echo "paper_train_argv: configuration value $v is not set" >&2; return 2; fi
  done
  # One thread and one loader worker per training: the run trains two models side by side on two cores.
  # --epochs is only an upper bound; --max-steps ends every training.
  paper_argv_=("$padepth" train --data "$data" --train-list "$lists/${trainset}_train.txt"
    --val-list "$lists/${trainset}_val.txt" --mode "$mode" --arch "$arch" --base "$BASE" --poolings "$POOLINGS"
    --width "$W" --height "$H" --epochs 1000 --max-steps "$steps" --val-every "$VAL_EVERY" --batch "$BATCH"
    --lr "$LR" --threads 1 --workers 1 --seed "$seed" --out "$out")
}

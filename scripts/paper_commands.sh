# Sourced, not run: the `padepth train` and `padepth eval` command lines of the paper reproduction,
# shared by scripts/reproduce_paper.sh (every model and evaluation of the tables) and
# scripts/pda_training_length.sh (which continues two of the models and scores them). Keeping them in
# one place means a continued model is trained with exactly the flags it started with (the trainer's
# --resume fingerprint would refuse a mismatch, but only after the fact) and scored like the tables.
#
#   paper_train_argv ARRAY PADEPTH DATA LISTS TRAINSET ARCH MODE SEED STEPS OUT
#   paper_eval_argv  ARRAY PADEPTH MODEL DATA LIST JSON
#
# Each fills the array named ARRAY with the argv. The training sizes come from the caller's
# configuration variables, the KEY=value pairs of a work folder's config.txt: BASE POOLINGS W H
# VAL_EVERY BATCH LR (callers run under `set -u`, so a missing one stops them). TRAINSET picks
# LISTS/TRAINSET_train.txt and LISTS/TRAINSET_val.txt. Output and variant flags (--quiet for
# training, --resume, eval's --report / noise / pose-source flags) are the caller's to add.

# One thread (and one loader worker) per process: the run trains or scores two side by side on two cores.
paper_train_argv() {
  local -n paper_argv_="$1"
  local padepth="$2" data="$3" lists="$4" trainset="$5" arch="$6" mode="$7" seed="$8" steps="$9" out="${10}"
  # --epochs is only an upper bound; --max-steps ends every training.
  paper_argv_=("$padepth" train --data "$data" --train-list "$lists/${trainset}_train.txt"
    --val-list "$lists/${trainset}_val.txt" --mode "$mode" --arch "$arch" --base "$BASE" --poolings "$POOLINGS"
    --width "$W" --height "$H" --epochs 1000 --max-steps "$steps" --val-every "$VAL_EVERY" --batch "$BATCH"
    --lr "$LR" --threads 1 --workers 1 --seed "$seed" --out "$out")
}

paper_eval_argv() {
  local -n paper_argv_="$1"
  paper_argv_=("$2" eval --model "$3" --data "$4" --list "$5" --breakdown pitch --threads 1 --batch 8 --quiet
    --json "$6")
}

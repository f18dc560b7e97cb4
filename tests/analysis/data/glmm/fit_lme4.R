# Reference fits for tests/analysis/test_glmm.py: lme4's glmer on trials.tsv.
#
#   Rscript tests/analysis/data/glmm/fit_lme4.R     # writes lme4_estimates.tsv beside it
#
# R and lme4 are not needed by the suite; they made the committed numbers (Debian:
# apt-get install r-base-core r-cran-lme4). For each strategy against the participants:
#
#   participants  correct ~ robot + (0 + human | participant) + (0 + robot | participant)
#                           + (1 | design_trial)
#   reference     the same + (1 | reference)   (layouts nested in their reference fabric)
#
# human / robot: 0/1 indicators of the row's agent; a robot row's participant is the one
# it was matched to. Fitted twice: lme4's defaults ("default") and with the penalised
# least squares and Nelder-Mead run to tight tolerances ("tight"), whose optimum is the
# Laplace deviance's own (lme4's default tolPwrss = 1e-7 stops the modes early: on this
# data its deviance is ~0.003 above the optimum and its SEs ~0.7 % off).
suppressMessages(library(lme4))
here <- dirname(sub("^--file=", "", grep("^--file=", commandArgs(FALSE), value = TRUE)))
d <- read.delim(file.path(here, "trials.tsv"), colClasses = c(participant = "character"))
d$participant <- factor(d$participant)
d$design_trial <- factor(d$design_trial)
d$reference <- factor(d$reference)
forms <- list(
  participants = correct ~ robot + (0 + human | participant) + (0 + robot | participant) +
    (1 | design_trial),
  reference = correct ~ robot + (0 + human | participant) + (0 + robot | participant) +
    (1 | design_trial) + (1 | reference))
controls <- list(
  default = glmerControl(),
  tight = glmerControl(optimizer = "Nelder_Mead", tolPwrss = 1e-11,
                       optCtrl = list(FtolAbs = 1e-12, FtolRel = 1e-15, XtolRel = 1e-12,
                                      maxfun = 1e5)))
out <- list()
for (strategy in setdiff(levels(factor(d$group)), "humans")) {
  s <- d[d$group %in% c("humans", strategy), ]
  s$human <- as.numeric(s$group == "humans")
  s$robot <- 1 - s$human
  for (model in names(forms)) for (control in names(controls)) {
    fit <- glmer(forms[[model]], data = s, family = binomial, control = controls[[control]])
    theta <- getME(fit, "theta")
    row <- function(kind, name, estimate, se = NA)
      data.frame(strategy = strategy, model = model, control = control, kind = kind,
                 name = name, estimate = estimate, se = se)
    parts <- list(row("fixed", names(fixef(fit)), unname(fixef(fit)),
                      unname(sqrt(diag(as.matrix(vcov(fit)))))),
                  row("sd", names(theta), unname(theta)),
                  row("loglik", "logLik", as.numeric(logLik(fit))))
    out[[length(out) + 1]] <- do.call(rbind, parts)
  }
}
res <- do.call(rbind, out)
res$estimate <- trimws(formatC(res$estimate, digits = 10, format = "g"))
res$se <- ifelse(is.na(res$se), "n/a", trimws(formatC(res$se, digits = 10, format = "g")))
header <- c(sprintf("# %s, lme4 %s, Matrix %s", R.version.string, packageVersion("lme4"),
                    packageVersion("Matrix")))
con <- file(file.path(here, "lme4_estimates.tsv"), "w")
writeLines(header, con)
write.table(res, con, sep = "\t", quote = FALSE, row.names = FALSE)
close(con)

# The paper's Figs. 6-13 (PNG in the report, PDF beside it) and one GIF per scene.


# The snapshot figures (Figs. 6, 8, 10, 12): one rule each, named after the figure, from the
# table SNAPSHOT_FIGURES in common.smk (title, panels, report category, points drawn).
for fig, snapshot_figure in SNAPSHOT_FIGURES.items():

    rule:
        name:
            fig
        input:
            lambda wildcards, fig=fig: figure_input(fig),
        output:
            png=report(
                f"results/figures/{fig}.png",
                caption=f"../report/{fig}.rst",
                category=snapshot_figure["category"],
            ),
            pdf=f"results/figures/{fig}.pdf",
        log:
            f"results/logs/figures/{fig}.log",
        localrule: True
        conda:
            "../envs/lga.yaml"
        params:
            labels=lambda wildcards, fig=fig: figure_labels(fig),
            title=snapshot_figure["title"],
            panels=snapshot_figure["panels"],
        script:
            "../scripts/snapshots.py"


rule fig07:
    input:
        lambda wildcards: figure_input("fig07"),
    output:
        png=report(
            "results/figures/fig07.png",
            caption="../report/fig07.rst",
            category="Box",
        ),
        pdf="results/figures/fig07.pdf",
    log:
        "results/logs/figures/fig07.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    script:
        "../scripts/entropy.py"


rule fig09:
    input:
        lambda wildcards: figure_input("fig09"),
    output:
        png=report(
            "results/figures/fig09.png",
            caption="../report/fig09.rst",
            category="Hopper",
        ),
        pdf="results/figures/fig09.pdf",
    log:
        "results/logs/figures/fig09.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    params:
        window=10,
    script:
        "../scripts/outflow.py"


rule fig11:
    input:
        spacetime=lambda wildcards: figure_input("fig11"),
        waves=lambda wildcards: figure_table("fig11", "waves"),
    output:
        png=report(
            "results/figures/fig11.png",
            caption="../report/fig11.rst",
            category="Pipe",
        ),
        pdf="results/figures/fig11.pdf",
    log:
        "results/logs/figures/fig11.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    params:
        zoom=500,
    script:
        "../scripts/spacetime.py"


rule fig13:
    input:
        stats=lambda wildcards: figure_table("fig13", "stats"),
        critical=lambda wildcards: figure_table("fig13", "critical"),
    output:
        png=report(
            "results/figures/fig13.png",
            caption="../report/fig13.rst",
            category="Jamming",
        ),
        pdf="results/figures/fig13.pdf",
    log:
        "results/logs/figures/fig13.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    params:
        confidence=config["confidence"],
    script:
        "../scripts/flow_density.py"


rule animation:
    input:
        animation_input,
    output:
        report(
            "results/animations/{name}.gif",
            caption="../report/animation.rst",
            category="Animations",
        ),
    log:
        "results/logs/animations/{name}.log",
    localrule: True
    conda:
        "../envs/lga.yaml"
    shell:
        "lga animate {input} --out {output} > {log} 2>&1"
